//! `preview.png`: a picture of a surface with coloured faces, polylines (loops, arcs,
//! field lines) and points (singularities), rendered in software with a depth buffer.
//!
//! The view is orthographic from a direction given by azimuth and elevation, the
//! surface flat-shaded with a headlight; lines and points are depth-tested against the
//! surface (with a small bias so lines lying on it show), and the image is supersampled
//! for smooth edges.

use glam::{DMat3, DVec3};
use thiserror::Error;

use crate::mesh::TriMesh;

/// Options of [`render_png`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewOptions {
    /// Image width in pixels. Default: `1024`.
    pub width: u32,
    /// Image height in pixels. Default: `768`.
    pub height: u32,
    /// Azimuth of the view direction around the z axis, degrees. Default: `35`.
    pub azimuth_deg: f64,
    /// Elevation of the view direction above the xy plane, degrees. Default: `25`.
    pub elevation_deg: f64,
    /// Supersampling factor per axis. Default: `2`.
    pub supersample: u32,
}

impl Default for PreviewOptions {
    fn default() -> Self {
        PreviewOptions {
            width: 1024,
            height: 768,
            azimuth_deg: 35.0,
            elevation_deg: 25.0,
            supersample: 2,
        }
    }
}

/// Why a preview could not be made.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PreviewError {
    /// The image size is zero or too large.
    #[error("invalid preview size {width} x {height} (supersampled by {supersample})")]
    Size {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// Supersampling asked for.
        supersample: u32,
    },
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encoding(String),
}

/// What to draw.
#[derive(Debug, Clone, Default)]
pub struct Scene<'a> {
    /// The surface.
    pub mesh: Option<&'a TriMesh>,
    /// A colour per face (default: light grey).
    pub face_colors: Option<&'a [[u8; 3]]>,
    /// Polylines: points, colour, width in output pixels.
    pub polylines: Vec<(Vec<DVec3>, [u8; 3], f64)>,
    /// Points: position, colour, radius in output pixels.
    pub points: Vec<(DVec3, [u8; 3], f64)>,
}

struct Canvas {
    w: usize,
    h: usize,
    color: Vec<[f32; 3]>,
    depth: Vec<f64>,
}

/// Renders the scene to PNG bytes.
pub fn render_png(scene: &Scene<'_>, options: &PreviewOptions) -> Result<Vec<u8>, PreviewError> {
    let ss = options.supersample.clamp(1, 4);
    let (w, h) = (
        options.width as usize * ss as usize,
        options.height as usize * ss as usize,
    );
    if w == 0 || h == 0 || w * h > 64_000_000 {
        return Err(PreviewError::Size {
            width: options.width,
            height: options.height,
            supersample: options.supersample,
        });
    }
    let (az, el) = (
        options.azimuth_deg.to_radians(),
        options.elevation_deg.to_radians(),
    );
    // Camera frame: `forward` points from the eye into the scene.
    let forward = -DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    let right = forward.cross(DVec3::Z).normalize_or(DVec3::X);
    let up = right.cross(forward);
    let view = DMat3::from_cols(right, up, forward).transpose();

    let mut canvas = Canvas {
        w,
        h,
        color: vec![[1.0, 1.0, 1.0]; w * h],
        depth: vec![f64::INFINITY; w * h],
    };
    // Fit the scene's bounding box in view space into the image with a margin.
    let mut points: Vec<DVec3> = Vec::new();
    if let Some(mesh) = scene.mesh {
        points.extend(mesh.positions().iter().map(|&p| view * p));
    }
    for (line, _, _) in &scene.polylines {
        points.extend(line.iter().map(|&p| view * p));
    }
    points.extend(scene.points.iter().map(|(p, _, _)| view * *p));
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    if !lo.is_finite() || !hi.is_finite() {
        return encode(&canvas, ss as usize, options);
    }
    let extent = (hi - lo).truncate().max(glam::DVec2::splat(1e-12));
    let scale = 0.92 * (w as f64 / extent.x).min(h as f64 / extent.y);
    let centre = 0.5 * (lo + hi);
    let project = |p: DVec3| -> DVec3 {
        let q = view * p;
        DVec3::new(
            0.5 * w as f64 + (q.x - centre.x) * scale,
            0.5 * h as f64 - (q.y - centre.y) * scale,
            q.z,
        )
    };
    let diag = (hi - lo).length();

    if let Some(mesh) = scene.mesh {
        for f in 0..mesh.n_faces() as u32 {
            let [a, b, c] = mesh.triangle_positions(f);
            let n = mesh.face_normal(f);
            // Headlight, lit from both sides so inner faces seen through holes show.
            let light = 0.25 + 0.75 * n.dot(-forward).abs();
            let base = scene
                .face_colors
                .and_then(|c| c.get(f as usize))
                .copied()
                .unwrap_or([205, 205, 210]);
            let rgb = base.map(|c| (f64::from(c) / 255.0 * light) as f32);
            fill_triangle(&mut canvas, [project(a), project(b), project(c)], rgb);
        }
    }
    let bias = 2e-3 * diag;
    let px = ss as f64;
    for (line, rgb, width) in &scene.polylines {
        let rgb = rgb.map(|c| f32::from(c) / 255.0);
        for seg in line.windows(2) {
            draw_segment(
                &mut canvas,
                project(seg[0]),
                project(seg[1]),
                width * px,
                rgb,
                bias,
            );
        }
    }
    for (p, rgb, radius) in &scene.points {
        let rgb = rgb.map(|c| f32::from(c) / 255.0);
        draw_disc(&mut canvas, project(*p), radius * px, rgb, bias);
    }
    encode(&canvas, ss as usize, options)
}

/// Rasterizes a triangle with a depth test.
fn fill_triangle(canvas: &mut Canvas, [a, b, c]: [DVec3; 3], rgb: [f32; 3]) {
    let area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if area.abs() < 1e-12 {
        return;
    }
    let x0 = a.x.min(b.x).min(c.x).floor().max(0.0) as usize;
    let x1 = (a.x.max(b.x).max(c.x).ceil() as usize).min(canvas.w.saturating_sub(1));
    let y0 = a.y.min(b.y).min(c.y).floor().max(0.0) as usize;
    let y1 = (a.y.max(b.y).max(c.y).ceil() as usize).min(canvas.h.saturating_sub(1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let wa = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
            let wb = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
            let wc = 1.0 - wa - wb;
            if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                continue;
            }
            let z = wa * a.z + wb * b.z + wc * c.z;
            let i = y * canvas.w + x;
            if z < canvas.depth[i] {
                canvas.depth[i] = z;
                canvas.color[i] = rgb;
            }
        }
    }
}

/// Draws a thick segment, visible where it is not behind the surface.
fn draw_segment(canvas: &mut Canvas, a: DVec3, b: DVec3, width: f64, rgb: [f32; 3], bias: f64) {
    let half = 0.5 * width.max(1.0);
    let x0 = (a.x.min(b.x) - half).floor().max(0.0) as usize;
    let x1 = ((a.x.max(b.x) + half).ceil() as usize).min(canvas.w.saturating_sub(1));
    let y0 = (a.y.min(b.y) - half).floor().max(0.0) as usize;
    let y1 = ((a.y.max(b.y) + half).ceil() as usize).min(canvas.h.saturating_sub(1));
    let d = b - a;
    let len2 = d.x * d.x + d.y * d.y;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let t = if len2 > 0.0 {
                (((px - a.x) * d.x + (py - a.y) * d.y) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qx, qy) = (a.x + t * d.x - px, a.y + t * d.y - py);
            if qx * qx + qy * qy > half * half {
                continue;
            }
            let z = a.z + t * d.z;
            let i = y * canvas.w + x;
            if z <= canvas.depth[i] + bias {
                canvas.color[i] = rgb;
            }
        }
    }
}

/// Draws a disc, visible where its centre is not behind the surface.
fn draw_disc(canvas: &mut Canvas, c: DVec3, radius: f64, rgb: [f32; 3], bias: f64) {
    let (cx, cy) = (c.x.round(), c.y.round());
    if cx < 0.0 || cy < 0.0 || cx as usize >= canvas.w || cy as usize >= canvas.h {
        return;
    }
    if c.z > canvas.depth[cy as usize * canvas.w + cx as usize] + bias {
        return;
    }
    draw_segment(canvas, c, c, 2.0 * radius, rgb, f64::INFINITY);
}

/// Downsamples and encodes the canvas as an 8-bit RGB PNG.
fn encode(canvas: &Canvas, ss: usize, options: &PreviewOptions) -> Result<Vec<u8>, PreviewError> {
    let (w, h) = (options.width as usize, options.height as usize);
    let mut data = Vec::with_capacity(w * h * 3);
    let norm = 1.0 / (ss * ss) as f32;
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0.0f32; 3];
            for sy in 0..ss {
                for sx in 0..ss {
                    let c = canvas.color[(y * ss + sy) * canvas.w + x * ss + sx];
                    for k in 0..3 {
                        sum[k] += c[k];
                    }
                }
            }
            for s in sum {
                data.push((s * norm * 255.0).round().clamp(0.0, 255.0) as u8);
            }
        }
    }
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, options.width, options.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder
            .write_header()
            .map_err(|e| PreviewError::Encoding(e.to_string()))?;
        writer
            .write_image_data(&data)
            .map_err(|e| PreviewError::Encoding(e.to_string()))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    #[test]
    fn renders_a_surface_with_a_visible_point_and_a_hidden_one() {
        let mesh = shapes::icosphere(1.0, 3);
        let options = PreviewOptions {
            width: 200,
            height: 150,
            ..PreviewOptions::default()
        };
        let az = options.azimuth_deg.to_radians();
        let el = options.elevation_deg.to_radians();
        let towards_eye = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let scene = Scene {
            mesh: Some(&mesh),
            points: vec![
                (towards_eye, [255, 0, 0], 4.0),
                (-towards_eye, [0, 0, 255], 4.0),
            ],
            ..Scene::default()
        };
        let (w, h, data) = decode(&render_png(&scene, &options).unwrap());
        assert_eq!((w, h), (200, 150));
        let pixel = |x: usize, y: usize| &data[3 * (y * 200 + x)..3 * (y * 200 + x) + 3];
        // The corner is background, the centre is the sphere with the red point on it.
        assert_eq!(pixel(0, 0), &[255, 255, 255]);
        let centre = pixel(100, 75);
        assert!(centre[0] > 200 && centre[1] < 60, "{centre:?}");
        // The blue point is behind the sphere: no pixel is blue.
        assert!(!data.chunks(3).any(|c| c[2] > 200 && c[0] < 60 && c[1] < 60));
    }

    #[test]
    fn empty_scene_and_bad_sizes() {
        let png = render_png(&Scene::default(), &PreviewOptions::default()).unwrap();
        assert_eq!(decode(&png).0, 1024);
        let bad = PreviewOptions {
            width: 0,
            ..PreviewOptions::default()
        };
        assert!(matches!(
            render_png(&Scene::default(), &bad),
            Err(PreviewError::Size { .. })
        ));
    }
}
