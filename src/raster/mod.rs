//! The preview rasterizer: a deterministic, parallel, fixed-point z-buffer rasterizer of apparent
//! geometry. It never re-solves physics: it draws the observer-frame triangles a [`crate::Frame`]
//! already holds, coloured by their per-vertex linear HDR colour.
//!
//! ## Projection
//!
//! A pinhole camera at the observer (the origin of the observer frame), oriented by `look`/`up`
//! ([`crate::camera::camera_rotation`]), with vertical field of view φ. A point with camera
//! coordinates (x, y, z) (camera looking along −z) lands at
//!
//! ```text
//! u = W/2 · (1 + f x / (a w)),   v = H/2 · (1 − f y / w),   w = −z,   f = 1/tan(φ/2),   a = W/H
//! ```
//!
//! (pixels, v downwards). This is a rectilinear (gnomonic) projection: straight lines stay
//! straight, and the angular size of a pixel shrinks as cos²θ away from the axis, so wide views
//! (Betts' city plates use 90°) stretch the edges of the image.
//!
//! ## Method
//!
//! Triangles are clipped in homogeneous coordinates against the near plane w = `near` and a
//! guard band four image-widths wide (so fixed-point coordinates stay small), then scanned with
//! half-space edge functions on a 1/256-pixel fixed-point grid and the top-left fill rule
//! (J. Pineda, "A Parallel Algorithm for Polygon Rasterization", SIGGRAPH 1988; the top-left rule
//! as in Direct3D and meshoptimizer's rasterizer): every pixel centre on a shared edge belongs to
//! exactly one of the two triangles. Colour is interpolated perspective-correctly (attributes/w
//! and 1/w interpolated in screen space); depth is 1/w, nearer wins, ties go to the earlier
//! triangle. A triangle whose bounds reach a single pixel centre (most triangles of a dense mesh)
//! is shaded at that centre while it is set up, and dropped there when it misses it, so drawing
//! it is one depth test. Bands of rows are rendered in parallel, each band drawing every triangle
//! in the same order, so the image is identical for any thread count. A [`Rasterizer`] keeps its
//! buffers between renders.

pub use crate::camera::Camera;
use crate::mesh::Texture;
use glam::{DVec2, DVec3, DVec4};
use rayon::prelude::*;

/// Rows per parallel band.
const BAND_ROWS: usize = 16;
/// Fixed-point subpixel bits.
const SUBPIXEL_BITS: u32 = 8;
const SUBPIXEL: f64 = (1u32 << SUBPIXEL_BITS) as f64;
/// Guard band, in units of the half image size (NDC): clipped to |x|, |y| ≤ GUARD · w.
const GUARD: f64 = 4.0;

/// A rendered image: linear HDR colour and, per pixel, which mesh covers it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear HDR RGB per pixel, row-major from the top-left.
    pub color: Vec<[f32; 3]>,
    /// 0 for background, else 1 + index of the mesh that covers the pixel.
    pub coverage: Vec<u32>,
}

/// One mesh to draw: observer-frame positions, per-vertex linear colour, triangles.
#[derive(Debug, Clone, Copy)]
pub struct DrawMesh<'a> {
    /// Observer-frame positions.
    pub positions: &'a [DVec3],
    /// Per-vertex linear HDR colour.
    pub colors: &'a [DVec3],
    /// Triangles as vertex indices.
    pub triangles: &'a [[u32; 3]],
    /// Round positions and colours to f32 before drawing, as a written .glb holds them (so an
    /// image of a frame is the image of its file).
    pub as_f32: bool,
    /// Texture coordinates (one per vertex) and a texture of linear HDR colour: when given,
    /// each pixel's colour is the texture's bilinear sample at its perspective-correct
    /// coordinates, and `colors` is not read.
    pub texture: Option<(&'a [DVec2], &'a Texture)>,
}

impl DrawMesh<'_> {
    /// Vertex `i`, rounded as asked.
    #[inline]
    fn vertex(&self, i: usize) -> (DVec3, DVec3) {
        // A textured mesh carries its coordinates where colours go; the texture is sampled once
        // the image is drawn.
        let c = match self.texture {
            Some((uvs, _)) => DVec3::new(uvs[i].x, uvs[i].y, 0.0),
            None => self.colors[i],
        };
        let p = self.positions[i];
        if self.as_f32 {
            (p.as_vec3().as_dvec3(), c.as_vec3().as_dvec3())
        } else {
            (p, c)
        }
    }
}

/// A triangle ready for scanning: fixed-point screen vertices and per-vertex 1/w and colour/w.
/// Fixed-point coordinates fit i32: the guard band keeps them within 2.5 image widths of the
/// image, at most 2.5 · 65536 · 256 < 2³¹.
///
/// A triangle that can reach only one pixel centre is shaded there as it is set up (exactly as
/// [`draw`] would shade it) and kept, if it covers that centre, as a `point`: its 1/w in
/// `inv_w[0]` and its colour in `color_w[0]`.
#[derive(Debug, Clone, Copy)]
struct Setup {
    x: [i32; 3],
    y: [i32; 3],
    inv_w: [f32; 3],
    color_w: [[f32; 3]; 3],
    rows: (u32, u32),
    cols: (u32, u32),
    mesh: u32,
    point: bool,
}

/// A screen triangle's edge functions E_k(p) = a_k p_x + b_k p_y + c_k (edge k runs from vertex
/// k+1 to vertex k+2, zero on it, positive inside), the top-left rule's bias and twice the area.
struct Edges {
    a: [i64; 3],
    b: [i64; 3],
    c: [i64; 3],
    bias: [i64; 3],
    area: f64,
}

impl Edges {
    fn of(t: &Setup) -> Edges {
        let mut a = [0i64; 3];
        let mut b = [0i64; 3];
        let mut c = [0i64; 3];
        let mut bias = [0i64; 3];
        let (x, y) = (t.x.map(i64::from), t.y.map(i64::from));
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            // E(p) = dx (py − yi) − dy (px − xi) = a px + b py + c
            a[k] = -dy;
            b[k] = dx;
            c[k] = dy * x[i] - dx * y[i];
            let top_left = dy < 0 || (dy == 0 && dx > 0);
            bias[k] = if top_left { 0 } else { -1 };
        }
        let area = (a[0] * x[0] + b[0] * y[0] + c[0]) as f64;
        Edges {
            a,
            b,
            c,
            bias,
            area,
        }
    }

    /// 1/w and colour of `t` where its edge functions are `e`, if that point is inside.
    #[inline]
    fn shade(&self, t: &Setup, e: [i64; 3]) -> Option<(f32, [f32; 3])> {
        let bias = self.bias;
        if !(e[0] + bias[0] >= 0 && e[1] + bias[1] >= 0 && e[2] + bias[2] >= 0) {
            return None;
        }
        let area = self.area;
        let l = [e[0] as f64 / area, e[1] as f64 / area, e[2] as f64 / area];
        let inv_w = (l[0] * f64::from(t.inv_w[0])
            + l[1] * f64::from(t.inv_w[1])
            + l[2] * f64::from(t.inv_w[2])) as f32;
        let mut rgb = [0f32; 3];
        for (ch, out) in rgb.iter_mut().enumerate() {
            let v = l[0] * f64::from(t.color_w[0][ch])
                + l[1] * f64::from(t.color_w[1][ch])
                + l[2] * f64::from(t.color_w[2][ch]);
            *out = (v / f64::from(inv_w)) as f32;
        }
        Some((inv_w, rgb))
    }

    /// The edge functions at the centre of pixel (`col`, `row`).
    #[inline]
    fn at_pixel(&self, col: usize, row: usize) -> [i64; 3] {
        let half = 1i64 << (SUBPIXEL_BITS - 1);
        let (px, py) = (
            ((col as i64) << SUBPIXEL_BITS) + half,
            ((row as i64) << SUBPIXEL_BITS) + half,
        );
        [0, 1, 2].map(|k| self.a[k] * px + self.b[k] * py + self.c[k])
    }
}

#[derive(Clone, Copy)]
struct ClipVertex {
    p: DVec4,
    c: DVec3,
}

fn lerp(a: ClipVertex, b: ClipVertex, t: f64) -> ClipVertex {
    ClipVertex {
        p: a.p + (b.p - a.p) * t,
        c: a.c + (b.c - a.c) * t,
    }
}

/// Sutherland–Hodgman against the half-space d(v) ≥ 0.
fn clip_polygon(poly: &[ClipVertex], d: impl Fn(DVec4) -> f64) -> Vec<ClipVertex> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (da, db) = (d(a.p), d(b.p));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(lerp(a, b, da / (da - db)));
        }
    }
    out
}

/// `x` rounded half away from zero, as `f64::round`, without a libm call (|x| < 2⁶²).
fn round_i64(x: f64) -> i64 {
    let t = x as i64;
    let frac = x - t as f64;
    if frac >= 0.5 {
        t + 1
    } else if frac <= -0.5 {
        t - 1
    } else {
        t
    }
}

/// Triangles per parallel work item of the set-up pass.
const SETUP_CHUNK: usize = 8192;

/// A chunk of screen triangles, in triangle order, binned by band of rows: band b's triangles
/// are `triangles[bins[start[b]..start[b + 1]]]`, in order.
#[derive(Debug, Clone, Default)]
struct Chunk {
    triangles: Vec<Setup>,
    start: Vec<u32>,
    bins: Vec<u32>,
}

impl Chunk {
    /// Bins `self.triangles` anew, reusing the bins' buffers.
    fn bin(&mut self, bands: usize) {
        let band_range = |t: &Setup| t.rows.0 as usize / BAND_ROWS..=t.rows.1 as usize / BAND_ROWS;
        let start = &mut self.start;
        start.clear();
        start.resize(bands + 2, 0);
        for t in &self.triangles {
            for b in band_range(t) {
                start[b + 2] += 1;
            }
        }
        for b in 2..start.len() {
            start[b] += start[b - 1];
        }
        self.bins.clear();
        self.bins.resize(start[bands + 1] as usize, 0);
        for (i, t) in self.triangles.iter().enumerate() {
            for b in band_range(t) {
                let slot = &mut start[b + 1];
                self.bins[*slot as usize] = i as u32;
                *slot += 1;
            }
        }
        start.pop();
    }

    fn band(&self, b: usize) -> impl Iterator<Item = &Setup> {
        self.bins[self.start[b] as usize..self.start[b + 1] as usize]
            .iter()
            .map(|&i| &self.triangles[i as usize])
    }
}

/// The rasterizer's working buffers, kept between renders so that a sequence of frames (or a
/// repeated render) allocates nothing once they have grown: the projected vertices, the screen
/// triangles binned per band, the depth buffer and the image.
#[derive(Debug, Clone, Default)]
pub struct Rasterizer {
    xy: Vec<(i32, i32)>,
    attributes: Vec<Attributes>,
    chunks: Vec<Chunk>,
    depth: Vec<f32>,
    image: Image,
}

impl Rasterizer {
    /// Renders meshes over `background` (linear RGB); the same image as [`render`].
    pub fn render(
        &mut self,
        camera: &Camera,
        meshes: &[DrawMesh<'_>],
        background: [f32; 3],
    ) -> &Image {
        let (w, h) = (camera.width as usize, camera.height as usize);
        let used = self.set_up(camera, meshes);
        let chunks = &self.chunks[..used];
        let textured = meshes.iter().any(|m| m.texture.is_some());
        let image = &mut self.image;
        image.width = camera.width;
        image.height = camera.height;
        refill(&mut image.color, w * h, background);
        refill(&mut image.coverage, w * h, 0);
        refill(&mut self.depth, w * h, 0.0);
        image
            .color
            .par_chunks_mut(BAND_ROWS * w)
            .zip(image.coverage.par_chunks_mut(BAND_ROWS * w))
            .zip(self.depth.par_chunks_mut(BAND_ROWS * w))
            .enumerate()
            .for_each(|(band, ((col, cov), dep))| {
                let row0 = band * BAND_ROWS;
                let row1 = (row0 + BAND_ROWS).min(h) - 1;
                for chunk in chunks {
                    for t in chunk.band(band) {
                        draw(t, row0, row1, w, col, cov, dep);
                    }
                }
                if textured {
                    for (c, m) in col.iter_mut().zip(cov.iter()) {
                        if let Some(Some((_, tex))) =
                            m.checked_sub(1).map(|m| meshes[m as usize].texture)
                        {
                            let uv = DVec2::new(f64::from(c[0]), f64::from(c[1]));
                            *c = tex.sample(uv).as_vec3().to_array();
                        }
                    }
                }
            });
        &self.image
    }

    /// The image of the last render, kept by the caller.
    pub fn into_image(self) -> Image {
        self.image
    }

    /// The screen triangles of every mesh into the first chunks (returns how many), each chunk
    /// [`SETUP_CHUNK`] triangles of one mesh in triangle order, set up in parallel: the chunks in
    /// order are the triangles in order, so the image does not depend on the thread count.
    fn set_up(&mut self, camera: &Camera, meshes: &[DrawMesh<'_>]) -> usize {
        let bands = (camera.height as usize).div_ceil(BAND_ROWS);
        let needed: usize = meshes
            .iter()
            .map(|m| m.triangles.len().div_ceil(SETUP_CHUNK))
            .sum();
        if self.chunks.len() < needed {
            self.chunks.resize_with(needed, Chunk::default);
        }
        let mut first = 0;
        for (mi, m) in meshes.iter().enumerate() {
            let clip_of = camera.clipper();
            let clip_vertex = |i: usize| {
                let (p, c) = m.vertex(i);
                ClipVertex { p: clip_of(p), c }
            };
            // Vertices inside the guard band, projected once (most triangles have all three
            // there): their fixed-point positions apart from their 1/w and colour/w, so that
            // the many triangles that reach no pixel centre are rejected reading 8 bytes a
            // corner.
            const OUTSIDE: (i32, i32) = (i32::MIN, i32::MIN);
            let project = |(i, (xy, attributes)): (usize, (&mut (i32, i32), &mut Attributes))| {
                let v = clip_vertex(i);
                (*xy, *attributes) = if v.p.is_finite() && v.c.is_finite() && inside(camera, &v) {
                    let (x, y, iw, cw) = screen_of(camera, &v);
                    ((x, y), (iw, cw))
                } else {
                    (OUTSIDE, (0.0, [0.0; 3]))
                };
            };
            let n = m.positions.len();
            // Every entry is written below: only the length matters.
            self.xy.resize(n, OUTSIDE);
            self.attributes.resize(n, (0.0, [0.0; 3]));
            let targets = self.xy.par_iter_mut().zip(self.attributes.par_iter_mut());
            targets
                .enumerate()
                .with_min_len(SETUP_CHUNK)
                .for_each(project);
            let (xy, attributes) = (&self.xy, &self.attributes);
            let set_up = |(chunk, triangles): (&mut Chunk, &[[u32; 3]])| {
                let part = &mut chunk.triangles;
                part.clear();
                for t in triangles {
                    let corners = t.map(|i| xy[i as usize]);
                    if !corners.contains(&OUTSIDE) {
                        if let Some(bounds) = screen_bounds(camera, corners) {
                            let v = [0, 1, 2].map(|k| {
                                let (iw, cw) = attributes[t[k] as usize];
                                (corners[k].0, corners[k].1, iw, cw)
                            });
                            push_setup(v, bounds, mi as u32, part);
                        }
                        continue;
                    }
                    let tri = t.map(|i| clip_vertex(i as usize));
                    setup_triangle(camera, &tri, mi as u32, part);
                }
                chunk.bin(bands);
            };
            let count = m.triangles.len().div_ceil(SETUP_CHUNK);
            self.chunks[first..first + count]
                .par_iter_mut()
                .zip(m.triangles.par_chunks(SETUP_CHUNK))
                .for_each(set_up);
            first += count;
        }
        first
    }
}

/// `v` made `n` copies of `value`, in its own allocation when that is large enough.
fn refill<T: Copy + Send + Sync>(v: &mut Vec<T>, n: usize, value: T) {
    v.clear();
    v.resize(n, value);
}

/// Whether a clip-space vertex is in front of the near plane and inside the guard band.
fn inside(camera: &Camera, v: &ClipVertex) -> bool {
    v.p.w >= camera.near && v.p.x.abs() <= GUARD * v.p.w && v.p.y.abs() <= GUARD * v.p.w
}

/// One triangle: clipped when it leaves the guard band or crosses the near plane, then fanned
/// into screen triangles.
fn setup_triangle(camera: &Camera, tri: &[ClipVertex; 3], mi: u32, out: &mut Vec<Setup>) {
    if tri.iter().any(|v| !v.p.is_finite() || !v.c.is_finite()) {
        return;
    }
    if tri.iter().all(|v| inside(camera, v)) {
        emit_fan(camera, tri, mi, out);
        return;
    }
    let mut p = clip_polygon(tri, |v| v.w - camera.near);
    for (sx, sy) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
        if p.len() < 3 {
            break;
        }
        p = clip_polygon(&p, |v| GUARD * v.w - sx * v.x - sy * v.y);
    }
    if p.len() >= 3 {
        emit_fan(camera, &p, mi, out);
    }
}

/// A vertex on the screen: fixed-point x and y, 1/w, colour/w.
type ScreenVertex = (i32, i32, f32, [f32; 3]);

/// A screen vertex's 1/w and colour/w.
type Attributes = (f32, [f32; 3]);

/// Where a screen triangle reaches pixel centres ([`screen_bounds`]): whether corners 1 and 2
/// swap, its rows and its columns.
type Bounds = (bool, (u32, u32), (u32, u32));

/// A clip-space vertex projected to the screen.
fn screen_of(camera: &Camera, v: &ClipVertex) -> ScreenVertex {
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    let iw = 1.0 / v.p.w;
    let sx = (0.5 + 0.5 * v.p.x * iw) * w;
    let sy = (0.5 - 0.5 * v.p.y * iw) * h;
    (
        round_i64(sx * SUBPIXEL) as i32,
        round_i64(sy * SUBPIXEL) as i32,
        iw as f32,
        (v.c * iw).to_array().map(|x| x as f32),
    )
}

/// A convex polygon in clip space as a fan of screen triangles (no allocation).
fn emit_fan(camera: &Camera, poly: &[ClipVertex], mi: u32, out: &mut Vec<Setup>) {
    let first = screen_of(camera, &poly[0]);
    let mut prev = screen_of(camera, &poly[1]);
    for next_v in &poly[2..] {
        let next = screen_of(camera, next_v);
        emit_screen_triangle(camera, [first, prev, next], mi, out);
        prev = next;
    }
}

/// Where a screen triangle of fixed-point corners `xy` reaches pixel centres: whether its
/// corners 1 and 2 swap to make it counter-clockwise, and its pixel rows and columns; `None`
/// when it has no area or covers no pixel centre.
fn screen_bounds(camera: &Camera, xy: [(i32, i32); 3]) -> Option<Bounds> {
    let (w, h) = (i64::from(camera.width), i64::from(camera.height));
    let (x, y) = (xy.map(|q| i64::from(q.0)), xy.map(|q| i64::from(q.1)));
    let area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
    if area == 0 {
        return None;
    }
    // Pixel rows and columns whose centres (k + ½) the triangle's bounds can reach, in fixed
    // point: ⌈(min − ½)⌉ and ⌊(max − ½)⌋ with ½ pixel = SUBPIXEL/2.
    let half = 1i64 << (SUBPIXEL_BITS - 1);
    let one = 1i64 << SUBPIXEL_BITS;
    let ceil_px = |a: i64| -(half - a).div_euclid(one);
    let floor_px = |a: i64| (a - half).div_euclid(one);
    let row_lo = ceil_px(y[0].min(y[1]).min(y[2])).max(0);
    let row_hi = floor_px(y[0].max(y[1]).max(y[2])).min(h - 1);
    let col_lo = ceil_px(x[0].min(x[1]).min(x[2])).max(0);
    let col_hi = floor_px(x[0].max(x[1]).max(x[2])).min(w - 1);
    if row_lo > row_hi || col_lo > col_hi {
        return None;
    }
    Some((
        area < 0,
        (row_lo as u32, row_hi as u32),
        (col_lo as u32, col_hi as u32),
    ))
}

/// A triangle of screen vertices whose bounds are `bounds` ([`screen_bounds`]); one that can
/// reach a single pixel centre is shaded there now and kept only if it covers it.
fn push_setup(mut v: [ScreenVertex; 3], (swap, rows, cols): Bounds, mi: u32, out: &mut Vec<Setup>) {
    if swap {
        v.swap(1, 2);
    }
    let mut t = Setup {
        x: v.map(|q| q.0),
        y: v.map(|q| q.1),
        inv_w: v.map(|q| q.2),
        color_w: v.map(|q| q.3),
        rows,
        cols,
        mesh: mi,
        point: false,
    };
    if rows.0 == rows.1 && cols.0 == cols.1 {
        let edges = Edges::of(&t);
        let Some((inv_w, rgb)) = edges.shade(&t, edges.at_pixel(cols.0 as usize, rows.0 as usize))
        else {
            return;
        };
        t.point = true;
        t.inv_w[0] = inv_w;
        t.color_w[0] = rgb;
    }
    out.push(t);
}

/// One screen triangle, unless it has no area or covers no pixel centre.
fn emit_screen_triangle(camera: &Camera, screen: [ScreenVertex; 3], mi: u32, out: &mut Vec<Setup>) {
    if let Some(bounds) = screen_bounds(camera, screen.map(|q| (q.0, q.1))) {
        push_setup(screen, bounds, mi, out);
    }
}

/// Renders meshes into a new image over `background` (linear RGB). [`Rasterizer::render`] gives
/// the same image and keeps its buffers for the next one.
pub fn render(camera: &Camera, meshes: &[DrawMesh<'_>], background: [f32; 3]) -> Image {
    let mut r = Rasterizer::default();
    r.render(camera, meshes, background);
    r.into_image()
}

fn draw(
    t: &Setup,
    row0: usize,
    row1: usize,
    w: usize,
    col: &mut [[f32; 3]],
    cov: &mut [u32],
    dep: &mut [f32],
) {
    let mut put = |idx: usize, (inv_w, rgb): (f32, [f32; 3])| {
        if inv_w > dep[idx] {
            dep[idx] = inv_w;
            cov[idx] = t.mesh + 1;
            col[idx] = rgb;
        }
    };
    if t.point {
        let idx = (t.rows.0 as usize - row0) * w + t.cols.0 as usize;
        put(idx, (t.inv_w[0], t.color_w[0]));
        return;
    }
    let edges = Edges::of(t);
    let r0 = (t.rows.0 as usize).max(row0);
    let r1 = (t.rows.1 as usize).min(row1);
    let cols = (t.cols.0 as usize, t.cols.1 as usize);
    let step = edges.a.map(|ak| ak << SUBPIXEL_BITS);
    for row in r0..=r1 {
        let mut e = edges.at_pixel(cols.0, row);
        let base = (row - row0) * w;
        for colx in cols.0..=cols.1 {
            if let Some(shaded) = edges.shade(t, e) {
                put(base + colx, shaded);
            }
            for k in 0..3 {
                e[k] += step[k];
            }
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(x: f64) -> f64 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The sRGB transfer function's inverse: an sRGB-encoded value in [0, 1] as linear light
/// (IEC 61966-2-1).
pub fn srgb_decode(x: f64) -> f64 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// Display encoding of a linear HDR colour: × `exposure`, hue-preserving clamp
/// ([`crate::spectrum::display_color`]), sRGB transfer, 8 bits.
pub fn display_srgb8(rgb: [f32; 3], exposure: f64) -> [u8; 3] {
    let c = crate::spectrum::display_color(DVec3::from_array(rgb.map(f64::from)) * exposure);
    c.to_array()
        .map(|x| (srgb_encode(x) * 255.0).round().clamp(0.0, 255.0) as u8)
}

impl Image {
    /// 8-bit sRGB pixels, row-major RGB.
    pub fn to_srgb8(&self, exposure: f64) -> Vec<u8> {
        self.color
            .iter()
            .flat_map(|c| display_srgb8(*c, exposure))
            .collect()
    }

    /// Pixels covered by any mesh.
    pub fn covered(&self) -> usize {
        self.coverage.iter().filter(|&&c| c != 0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_rounding_is_f64_round() {
        let mut x = -1234.567_f64;
        let special = [
            0.5,
            -0.5,
            1.5,
            2.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            1e15 + 0.5,
            0.0,
            -0.0,
        ];
        for v in special {
            assert_eq!(round_i64(v), v.round() as i64, "{v}");
        }
        for _ in 0..100_000 {
            x = (x * 1.000_37 + 0.618_033_988_7) % 5000.0;
            for v in [x, -x, x * 256.0, x.floor() + 0.5] {
                assert_eq!(round_i64(v), v.round() as i64, "{v}");
            }
        }
    }

    use glam::DQuat;

    fn camera(w: u32, h: u32) -> Camera {
        Camera {
            rotation: DQuat::IDENTITY,
            fov_y: 90f64.to_radians(),
            width: w,
            height: h,
            near: 1e-3,
        }
    }

    #[test]
    fn shared_edges_cover_every_pixel_once() {
        // A square split along its diagonal, covering the whole image exactly.
        let p = [
            DVec3::new(-1.0, -1.0, -1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(1.0, 1.0, -1.0),
            DVec3::new(-1.0, 1.0, -1.0),
        ];
        let c = [DVec3::ONE; 4];
        let t = [[0, 1, 2], [0, 2, 3]];
        let cam = camera(37, 37);
        let img = render(
            &cam,
            &[DrawMesh {
                positions: &p,
                colors: &c,
                triangles: &t,
                as_f32: false,
                texture: None,
            }],
            [0.0; 3],
        );
        assert_eq!(img.covered(), 37 * 37);
        // Each triangle alone: the two counts add up to the total (no double coverage, no gaps).
        let a = render(
            &cam,
            &[DrawMesh {
                positions: &p,
                colors: &c,
                triangles: &t[..1],
                as_f32: false,
                texture: None,
            }],
            [0.0; 3],
        )
        .covered();
        let b = render(
            &cam,
            &[DrawMesh {
                positions: &p,
                colors: &c,
                triangles: &t[1..],
                as_f32: false,
                texture: None,
            }],
            [0.0; 3],
        )
        .covered();
        assert_eq!(a + b, 37 * 37);
    }

    /// A triangle of about a tenth of a pixel around the centre of pixel (`col`, `row`) of a
    /// `size`-pixel square image of [`camera`], at depth `z`.
    fn speck(col: u32, row: u32, size: u32, z: f64) -> [DVec3; 3] {
        let ndc = |px: f64, py: f64| {
            let (x, y) = (
                2.0 * px / f64::from(size) - 1.0,
                1.0 - 2.0 * py / f64::from(size),
            );
            DVec3::new(x * -z, y * -z, z)
        };
        let (cx, cy) = (f64::from(col) + 0.5, f64::from(row) + 0.5);
        [
            ndc(cx - 0.1, cy + 0.1),
            ndc(cx + 0.1, cy + 0.1),
            ndc(cx, cy - 0.1),
        ]
    }

    #[test]
    fn sub_pixel_triangles_keep_the_depth_and_order_rules() {
        let size = 32;
        let big = [
            DVec3::new(-1.0, -1.0, -1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(0.0, 1.0, -1.0),
        ];
        let (same, nearer) = (speck(16, 16, size, -1.0), speck(16, 16, size, -0.5));
        let colors = [DVec3::ONE; 3];
        let mesh = |p: &[DVec3; 3]| -> Vec<DVec3> { p.to_vec() };
        let (big, same, nearer) = (mesh(&big), mesh(&same), mesh(&nearer));
        let draw = |order: &[&Vec<DVec3>]| {
            let meshes: Vec<DrawMesh<'_>> = order
                .iter()
                .map(|p| DrawMesh {
                    positions: p,
                    colors: &colors,
                    triangles: &[[0, 1, 2]],
                    as_f32: false,
                    texture: None,
                })
                .collect();
            render(&camera(size, size), &meshes, [0.0; 3]).coverage[(16 * size + 16) as usize]
        };
        // At equal depth the earlier triangle keeps the pixel, whichever is the sub-pixel one.
        assert_eq!(draw(&[&big, &same]), 1);
        assert_eq!(draw(&[&same, &big]), 1);
        // A nearer one wins, before or after.
        assert_eq!(draw(&[&big, &nearer]), 2);
        assert_eq!(draw(&[&nearer, &big]), 1);
        // Alone, the speck covers its pixel and nothing else.
        let img = render(
            &camera(size, size),
            &[DrawMesh {
                positions: &same,
                colors: &colors,
                triangles: &[[0, 1, 2]],
                as_f32: false,
                texture: None,
            }],
            [0.0; 3],
        );
        assert_eq!(img.covered(), 1);
        assert!((img.color[(16 * size + 16) as usize][0] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_reused_rasterizer_draws_what_a_new_one_draws() {
        // A fan of many thin triangles (some sub-pixel) and a single large one, at two sizes.
        let fan: Vec<DVec3> = (0..400)
            .map(|i| {
                let a = f64::from(i) * 0.0157;
                DVec3::new(0.9 * a.cos(), 0.9 * a.sin(), -1.0 - 0.001 * f64::from(i))
            })
            .chain([DVec3::new(0.0, 0.0, -1.5)])
            .collect();
        let fan_colors: Vec<DVec3> = (0..fan.len())
            .map(|i| DVec3::new(i as f64 / 400.0, 0.5, 1.0))
            .collect();
        let fan_triangles: Vec<[u32; 3]> = (0..399).map(|i| [400, i, i + 1]).collect();
        let quad = [
            DVec3::new(-2.0, -2.0, -3.0),
            DVec3::new(2.0, -2.0, -3.0),
            DVec3::new(0.0, 2.0, -3.0),
        ];
        let quad_colors = [DVec3::X; 3];
        let both = [
            DrawMesh {
                positions: &quad,
                colors: &quad_colors,
                triangles: &[[0, 1, 2]],
                as_f32: false,
                texture: None,
            },
            DrawMesh {
                positions: &fan,
                colors: &fan_colors,
                triangles: &fan_triangles,
                as_f32: true,
                texture: None,
            },
        ];
        let (large, small) = (camera(96, 64), camera(40, 40));
        let mut r = Rasterizer::default();
        for (cam, meshes) in [
            (&large, &both[..]),
            (&small, &both[..1]),
            (&large, &both[..]),
            (&small, &both[1..]),
        ] {
            let fresh = render(cam, meshes, [0.1, 0.2, 0.3]);
            assert!(fresh.covered() > 0);
            assert_eq!(r.render(cam, meshes, [0.1, 0.2, 0.3]), &fresh);
        }
    }

    #[test]
    fn triangle_behind_the_camera_is_clipped_not_garbage() {
        // Two corners in front (on the line v = 0.25 H), one behind: the visible part is everything
        // of the image above that line, between the two edges fanning out to infinity.
        let p = [
            DVec3::new(-1.0, 0.5, -1.0),
            DVec3::new(1.0, 0.5, -1.0),
            DVec3::new(0.0, -0.5, 5.0),
        ];
        let c = [DVec3::ONE; 3];
        let img = render(
            &camera(64, 64),
            &[DrawMesh {
                positions: &p,
                colors: &c,
                triangles: &[[0, 1, 2]],
                as_f32: false,
                texture: None,
            }],
            [0.0; 3],
        );
        assert!(img.covered() > 16 * 64 / 2, "covered {}", img.covered());
        // Nothing below the front edge (rows ≥ 16 in a 64-row image).
        assert!(img.coverage[17 * 64..].iter().all(|&c| c == 0));
        assert!(img.color.iter().flatten().all(|x| x.is_finite()));
    }

    #[test]
    fn srgb_transfer_known_values() {
        assert_eq!(display_srgb8([0.0, 1.0, 0.214_041_14], 1.0), [0, 255, 128]);
    }
}
