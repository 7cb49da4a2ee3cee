//! A real Slurm on this machine: the job array of scripts/slurm exports a bundled example in
//! four shards into one folder, the dependent job verifies it, and every frame is there, listed
//! once and valid glTF.
//!
//! The test starts what it needs from Debian's `slurm-wlm` and `munge` (scripts/setup.sh installs
//! them): `munged` when no munge daemon answers, then `slurmctld` and `slurmd` with a one-node
//! configuration in a scratch folder (ProctrackType=proctrack/linuxproc, TaskPlugin=task/none,
//! state, spool, logs and pid files there, free ports), and stops the daemons it started by their
//! pid files, also when it fails. If they cannot start, it fails with Slurm's own log lines.

use crate::common::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Daemons started by this test, stopped (SIGTERM by pid file) when it ends.
struct Daemons {
    pid_files: Vec<PathBuf>,
    logs: Vec<PathBuf>,
}

impl Daemons {
    fn log_tails(&self) -> String {
        let mut out = String::new();
        for log in &self.logs {
            let text = std::fs::read_to_string(log).unwrap_or_default();
            let lines: Vec<&str> = text.lines().collect();
            out += &format!("--- {} (last lines)\n", log.display());
            for l in &lines[lines.len().saturating_sub(15)..] {
                out += l;
                out.push('\n');
            }
        }
        out
    }
}

impl Drop for Daemons {
    fn drop(&mut self) {
        for pid_file in self.pid_files.iter().rev() {
            let Ok(pid) = std::fs::read_to_string(pid_file) else {
                continue;
            };
            let pid = pid.trim();
            let _ = Command::new("kill").arg(pid).status();
            let proc = Path::new("/proc").join(pid);
            let t = Instant::now();
            while proc.exists() && t.elapsed() < Duration::from_secs(10) {
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
}

fn tool(name: &str) -> PathBuf {
    for dir in ["/usr/sbin", "/usr/bin", "/sbin", "/bin"] {
        let p = Path::new(dir).join(name);
        if p.exists() {
            return p;
        }
    }
    panic!("{name} is not installed (scripts/setup.sh installs Debian's slurm-wlm and munge)");
}

/// Two distinct free ports (both held while they are chosen).
fn free_ports() -> (u16, u16) {
    let a = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let b = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    (
        a.local_addr().unwrap().port(),
        b.local_addr().unwrap().port(),
    )
}

fn munge_answers() -> bool {
    Command::new(tool("munge"))
        .arg("-n")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn wait_for(what: &str, limit: Duration, daemons: &Daemons, mut ready: impl FnMut() -> bool) {
    let t = Instant::now();
    while !ready() {
        assert!(
            t.elapsed() < limit,
            "{what} not within {} s\n{}",
            limit.as_secs(),
            daemons.log_tails()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn run_ok(c: &mut Command, daemons: &Daemons) -> String {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{c:?}: {}{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
        daemons.log_tails()
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_slurm_job_array_exports_shards_and_the_dependent_job_verifies_them() {
    let is_root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.trim_ascii() == b"0");
    assert!(is_root, "the Slurm test runs slurmctld and slurmd as root");
    let dir = scratch("slurm");
    let mut daemons = Daemons {
        pid_files: Vec::new(),
        logs: Vec::new(),
    };

    if !munge_answers() {
        let run = Path::new("/run/munge");
        std::fs::create_dir_all(run).unwrap();
        run_ok(
            Command::new("chown").args(["munge:munge", "/run/munge"]),
            &daemons,
        );
        daemons.pid_files.push(run.join("munged.pid"));
        daemons
            .logs
            .push(PathBuf::from("/var/log/munge/munged.log"));
        run_ok(
            Command::new("runuser")
                .args(["-u", "munge", "--"])
                .arg(tool("munged")),
            &daemons,
        );
        wait_for(
            "munged answering",
            Duration::from_secs(20),
            &daemons,
            munge_answers,
        );
    }

    let d = dir.display();
    let ports = free_ports();
    let conf = dir.join("slurm.conf");
    for sub in ["state", "spool"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    std::fs::write(
        &conf,
        format!(
            "ClusterName=relexporttest\nSlurmctldHost=localhost\nSlurmctldPort={}\nSlurmdPort={}\n\
             SlurmUser=root\nAuthType=auth/munge\nProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n\
             MpiDefault=none\nReturnToService=2\nStateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool\nSlurmctldPidFile={d}/slurmctld.pid\n\
             SlurmdPidFile={d}/slurmd.pid\nSlurmctldLogFile={d}/slurmctld.log\n\
             SlurmdLogFile={d}/slurmd.log\nNodeName=localhost CPUs=2 State=UNKNOWN\n\
             PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n",
            ports.0, ports.1
        ),
    )
    .unwrap();
    let slurm = |name: &str| {
        let mut c = Command::new(tool(name));
        c.env("SLURM_CONF", &conf).current_dir(&dir);
        c
    };
    daemons.logs.push(dir.join("slurmctld.log"));
    daemons.logs.push(dir.join("slurmd.log"));
    daemons.pid_files.push(dir.join("slurmctld.pid"));
    run_ok(slurm("slurmctld").arg("-f").arg(&conf), &daemons);
    daemons.pid_files.push(dir.join("slurmd.pid"));
    run_ok(
        slurm("slurmd")
            .arg("-f")
            .arg(&conf)
            .args(["-N", "localhost"]),
        &daemons,
    );
    wait_for(
        "the node idle in sinfo",
        Duration::from_secs(60),
        &daemons,
        || {
            slurm("sinfo")
                .args(["-h", "-o", "%T"])
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        },
    );

    // The two commands a cluster user types: shards, then the array and its dependent job.
    let scene = repo().join("examples/plate2_two_ships.toml");
    let out = dir.join("out");
    let submitted = run_ok(
        Command::new(repo().join("scripts/slurm/submit.sh"))
            .arg(&scene)
            .arg(&out)
            .arg("4")
            .env("SLURM_CONF", &conf)
            .env(
                "PATH",
                format!(
                    "/usr/bin:/usr/sbin:/bin:{}",
                    std::env::var("PATH").unwrap_or_default()
                ),
            )
            .env("RELEXPORT", env!("CARGO_BIN_EXE_relexport"))
            .env("RELEXPORT_NODE_MODULES", validator_modules())
            .env("RELEXPORT_REPO", repo())
            .current_dir(&dir),
        &daemons,
    );
    let ids: Vec<&str> = submitted
        .split("job ")
        .skip(1)
        .filter_map(|w| w.split(|c: char| !c.is_ascii_digit()).next())
        .filter(|w| !w.is_empty())
        .collect();
    assert_eq!(ids.len(), 2, "job ids in {submitted:?}");
    wait_for(
        "the jobs to finish",
        Duration::from_secs(300),
        &daemons,
        || {
            slurm("squeue")
                .arg("-h")
                .output()
                .is_ok_and(|o| o.status.success() && o.stdout.trim_ascii().is_empty())
        },
    );
    for id in &ids {
        let state = run_ok(slurm("scontrol").args(["show", "job", id]), &daemons);
        let states: Vec<&str> = state
            .split_whitespace()
            .filter_map(|w| w.strip_prefix("JobState="))
            .collect();
        let expected = if id == &ids[0] { 4 } else { 1 };
        assert_eq!(states, vec!["COMPLETED"; expected], "job {id}:\n{state}");
    }

    let log =
        std::fs::read_to_string(dir.join(format!("relexport-verify-{}.log", ids[1]))).unwrap();
    assert!(
        log.contains("241 of 241 frame(s) listed and complete"),
        "{log}"
    );
    assert_eq!(
        log.matches(": 0 errors").count(),
        241,
        "the validator ran on every frame:\n{log}"
    );
    let m = manifest(&out);
    assert_eq!(
        m.frames.iter().map(|f| f.index).collect::<Vec<_>>(),
        (0..241).collect::<Vec<_>>()
    );
    for task in 0..4 {
        let text =
            std::fs::read_to_string(dir.join(format!("relexport-export-{}_{task}.log", ids[0])))
                .unwrap();
        assert!(text.contains(&format!("task {task}: frames")), "{text}");
    }
    assert!(relexport()
        .arg("verify")
        .arg(&out)
        .status()
        .unwrap()
        .success());

    // A task cancelled mid-run is resubmitted alone, by its id: it exports only its own shard,
    // and the folder completes to what one machine writes.
    let heavy = heavy_scene(&dir, 120, 384);
    let out2 = dir.join("out2");
    let sbatch = |array: &str| {
        let mut c = slurm("sbatch");
        c.args(["--parsable", "--array", array])
            .arg(repo().join("scripts/slurm/export_array.sbatch"))
            .arg(&heavy)
            .arg(&out2)
            .env("RELEXPORT_SHARDS", "6")
            .env("RELEXPORT", env!("CARGO_BIN_EXE_relexport"));
        let id = run_ok(&mut c, &daemons);
        id.trim().split(';').next().unwrap().to_string()
    };
    let squeue_empty = || {
        slurm("squeue")
            .arg("-h")
            .output()
            .is_ok_and(|o| o.status.success() && o.stdout.trim_ascii().is_empty())
    };
    let first = sbatch("0-5");
    // Task 3 of 6 (frames 60..79, a few seconds of work): cancel it as soon as it runs.
    let task3 = format!("{first}_3");
    let started = Instant::now();
    while !slurm("squeue")
        .args(["-h", "-o", "%T", "-j", &task3])
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("RUNNING"))
    {
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "task 3 never ran\n{}",
            daemons.log_tails()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    run_ok(slurm("scancel").arg(&task3), &daemons);
    wait_for(
        "the first array to end",
        Duration::from_secs(300),
        &daemons,
        squeue_empty,
    );
    let listed = |m: &relexport_exporters::manifest::Manifest| -> Vec<u32> {
        m.frames.iter().map(|f| f.index).collect()
    };
    let before = manifest(&out2);
    let missing: Vec<u32> = (0..120).filter(|k| !listed(&before).contains(k)).collect();
    assert!(
        !missing.is_empty() && missing.iter().all(|k| (60..80).contains(k)),
        "the cancelled task's frames alone are missing: {missing:?}"
    );
    let stamp = |k: u32| {
        std::fs::metadata(out2.join(format!("frame_{k:05}.glb")))
            .and_then(|m| m.modified())
            .unwrap()
    };
    let others: Vec<(u32, std::time::SystemTime)> = (0..120)
        .filter(|k| !(60..80).contains(k))
        .map(|k| (k, stamp(k)))
        .collect();
    let again = sbatch("3");
    wait_for(
        "the resubmitted task",
        Duration::from_secs(300),
        &daemons,
        squeue_empty,
    );
    let log = std::fs::read_to_string(dir.join(format!("relexport-export-{again}_3.log")))
        .unwrap_or_default();
    assert!(log.contains("task 3: frames 60..79"), "{log}");
    for (k, t) in &others {
        assert_eq!(
            stamp(*k),
            *t,
            "frame {k} of another shard was written again"
        );
    }
    let after = manifest(&out2);
    assert_eq!(listed(&after), (0..120).collect::<Vec<_>>());
    // The same folder as one machine's export.
    let one = dir.join("one");
    let o = relexport()
        .arg("export")
        .arg(&heavy)
        .arg("-o")
        .arg(&one)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 0..120 {
        let name = format!("frame_{k:05}.glb");
        assert!(
            std::fs::read(out2.join(&name)).unwrap() == std::fs::read(one.join(&name)).unwrap(),
            "{name} differs from the one-machine export"
        );
    }
    assert_eq!(after.frames, manifest(&one).frames);
    assert!(relexport()
        .arg("verify")
        .arg(&out2)
        .status()
        .unwrap()
        .success());
}
