//! `view.html`: a self-contained interactive viewer of the layout (`CONTRACT.md`).
//!
//! The page is the template `view.html` with two JSON blocks filled in: the report,
//! whole, and the scene. Nothing is loaded from the network; the WebGL code is
//! hand-written in the template. To keep a 100K-triangle mesh to a few MB, the scene's
//! arrays are binary and base64-encoded: every point quantised to u16 in one bounding
//! box shared by all layers, indices as u32, face colours as u8 RGB, all little-endian.
//!
//! The scene JSON, for tests and other readers:
//!
//! ```text
//! { "box_min": [x, y, z], "box_size": [sx, sy, sz],
//!   "surface": {"vertices", "triangles", "positions": u16×3, "indices": u32×3, "colours": u8×3},
//!   "arcs": {"count", "points", "offsets": u32×(count+1), "positions": u16×3},
//!   "nodes": {"count", "positions": u16×3},
//!   "singularities": {"count", "positions": u16×3, "indices": i32},
//!   "quads": null | {"vertices", "count", "positions": u16×3, "indices": u32×4} }
//! ```
//!
//! A coordinate decodes as `box_min + q / 65535 · box_size`.

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use dualloops::DVec3;
use dualloops::mesh::TriMesh;
use dualloops::report::Report;
use serde::Serialize;

/// What the viewer shows.
pub struct ViewScene<'a> {
    /// The surface (the layout's mesh).
    pub mesh: &'a TriMesh,
    /// One colour per triangle of `mesh` (its patch's colour).
    pub face_colours: &'a [[u8; 3]],
    /// The layout arcs as polylines on the surface.
    pub arcs: &'a [Vec<DVec3>],
    /// The layout's nodes.
    pub nodes: &'a [DVec3],
    /// The cross-field singularities: position and index (in quarters: +1 / -1 ...).
    pub singularities: &'a [(DVec3, i32)],
    /// The quad mesh, when there is one: vertex positions and quads.
    pub quads: Option<(&'a [DVec3], &'a [[u32; 4]])>,
    /// The report, embedded whole as JSON (the panel reads its main numbers).
    pub report: &'a Report,
}

/// The page template; the data replaces its two placeholders.
const TEMPLATE: &str = include_str!("view.html");
const REPORT_PLACEHOLDER: &str = "{{REPORT_JSON}}";
const SCENE_PLACEHOLDER: &str = "{{SCENE_JSON}}";

/// The colour of faces that `face_colours` does not cover (a neutral grey).
const MISSING_COLOUR: [u8; 3] = [180, 180, 180];

/// The viewer page, self-contained.
///
/// Never panics: non-finite coordinates quantise onto the box's sides, a degenerate or
/// empty bounding box gets a unit extent, missing face colours are grey, and quad
/// indices out of range are skipped by the page. The output is deterministic.
pub fn view_html(scene: &ViewScene<'_>) -> Result<Vec<u8>, serde_json::Error> {
    let report = script_safe(&serde_json::to_string(scene.report)?);
    let data = script_safe(&serde_json::to_string(&SceneData::new(scene))?);
    // Split the template itself, so that data containing a placeholder's text cannot
    // be substituted again.
    let (head, rest) = TEMPLATE
        .split_once(REPORT_PLACEHOLDER)
        .expect("view.html has the report placeholder");
    let (middle, tail) = rest
        .split_once(SCENE_PLACEHOLDER)
        .expect("view.html has the scene placeholder after the report's");
    let mut page = String::with_capacity(TEMPLATE.len() + report.len() + data.len());
    for part in [head, &report, middle, &data, tail] {
        page.push_str(part);
    }
    Ok(page.into_bytes())
}

/// JSON made safe inside a `<script>` element: `<` only occurs inside JSON strings,
/// where `\u003c` means the same, and without it no `</script>` or `<!--` can end or
/// confuse the element.
fn script_safe(json: &str) -> String {
    json.replace('<', "\\u003c")
}

/// The scene JSON (see the module docs).
#[derive(Serialize)]
struct SceneData {
    box_min: [f64; 3],
    box_size: [f64; 3],
    surface: SurfaceData,
    arcs: ArcsData,
    nodes: PointsData,
    singularities: SingularitiesData,
    quads: Option<QuadsData>,
}

#[derive(Serialize)]
struct SurfaceData {
    vertices: usize,
    triangles: usize,
    positions: String,
    indices: String,
    colours: String,
}

#[derive(Serialize)]
struct ArcsData {
    count: usize,
    points: usize,
    offsets: String,
    positions: String,
}

#[derive(Serialize)]
struct PointsData {
    count: usize,
    positions: String,
}

#[derive(Serialize)]
struct SingularitiesData {
    count: usize,
    positions: String,
    indices: String,
}

#[derive(Serialize)]
struct QuadsData {
    vertices: usize,
    count: usize,
    positions: String,
    indices: String,
}

impl SceneData {
    fn new(scene: &ViewScene<'_>) -> Self {
        let mesh = scene.mesh;
        let arc_points = || scene.arcs.iter().flatten();
        let sing_points = || scene.singularities.iter().map(|(p, _)| p);
        let quad_points = scene.quads.map_or(&[][..], |(p, _)| p);
        let qbox = QuantBox::around(
            mesh.positions()
                .iter()
                .chain(arc_points())
                .chain(scene.nodes)
                .chain(sing_points())
                .chain(quad_points),
        );

        let n_faces = mesh.n_faces();
        let mut indices = Vec::with_capacity(12 * n_faces);
        let mut colours = Vec::with_capacity(3 * n_faces);
        for f in 0..n_faces {
            for v in mesh.triangle(f as u32) {
                indices.extend_from_slice(&v.to_le_bytes());
            }
            colours.extend_from_slice(scene.face_colours.get(f).unwrap_or(&MISSING_COLOUR));
        }

        let mut offsets = Vec::with_capacity(4 * (scene.arcs.len() + 1));
        let mut total = 0usize;
        offsets.extend_from_slice(&0u32.to_le_bytes());
        for arc in scene.arcs {
            total += arc.len();
            offsets.extend_from_slice(&(total as u32).to_le_bytes());
        }

        let sing_indices: Vec<u8> = scene
            .singularities
            .iter()
            .flat_map(|&(_, index)| index.to_le_bytes())
            .collect();

        let quads = scene.quads.map(|(positions, quads)| QuadsData {
            vertices: positions.len(),
            count: quads.len(),
            positions: qbox.encode(positions),
            indices: STANDARD.encode(
                quads
                    .iter()
                    .flatten()
                    .flat_map(|i| i.to_le_bytes())
                    .collect::<Vec<u8>>(),
            ),
        });

        SceneData {
            box_min: qbox.min.to_array(),
            box_size: qbox.size.to_array(),
            surface: SurfaceData {
                vertices: mesh.n_vertices(),
                triangles: n_faces,
                positions: qbox.encode(mesh.positions()),
                indices: STANDARD.encode(&indices),
                colours: STANDARD.encode(&colours),
            },
            arcs: ArcsData {
                count: scene.arcs.len(),
                points: total,
                offsets: STANDARD.encode(&offsets),
                positions: qbox.encode(arc_points()),
            },
            nodes: PointsData {
                count: scene.nodes.len(),
                positions: qbox.encode(scene.nodes),
            },
            singularities: SingularitiesData {
                count: scene.singularities.len(),
                positions: qbox.encode(sing_points()),
                indices: STANDARD.encode(&sing_indices),
            },
            quads,
        }
    }
}

/// The box points are quantised in: finite, every side positive.
struct QuantBox {
    min: DVec3,
    size: DVec3,
}

impl QuantBox {
    /// The bounding box of the finite points. A flat side gets the longest side's
    /// length (1 when all are flat, or there are no points), centred on the points, so
    /// the page can still frame and orbit them.
    fn around<'p>(points: impl IntoIterator<Item = &'p DVec3>) -> Self {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for p in points.into_iter().filter(|p| p.is_finite()) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if !lo.is_finite() {
            (lo, hi) = (DVec3::ZERO, DVec3::ZERO);
        }
        // hi − lo can overflow to infinity for coordinates near f64::MAX.
        let size = (hi - lo).min(DVec3::splat(f64::MAX));
        let longest = size.max_element();
        let fallback = if longest > 0.0 { longest } else { 1.0 };
        let mut min = lo;
        let mut out = size;
        for k in 0..3 {
            if size[k] <= 0.0 {
                out[k] = fallback;
                min[k] = lo[k] - 0.5 * fallback;
            }
        }
        QuantBox { min, size: out }
    }

    /// Base64 of the points as u16 triples, little-endian.
    fn encode<'p>(&self, points: impl IntoIterator<Item = &'p DVec3>) -> String {
        let mut bytes = Vec::new();
        for p in points {
            for k in 0..3 {
                // `as` saturates and maps NaN to 0: no input can panic here.
                let q = ((p[k] - self.min[k]) / self.size[k] * 65535.0).round() as u16;
                bytes.extend_from_slice(&q.to_le_bytes());
            }
        }
        STANDARD.encode(&bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dualloops::mesh::shapes;

    /// The text of `<script type="application/json" id="ID">…</script>`.
    fn json_block<'p>(page: &'p str, id: &str) -> &'p str {
        let open = format!("<script type=\"application/json\" id=\"{id}\">");
        let start = page.find(&open).expect("block present") + open.len();
        let len = page[start..].find("</script>").expect("block closed");
        &page[start..start + len]
    }

    fn decode(value: &serde_json::Value) -> Vec<u8> {
        STANDARD
            .decode(value.as_str().expect("base64 string"))
            .expect("valid base64")
    }

    fn u16s(bytes: &[u8]) -> Vec<u16> {
        bytes
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect()
    }

    fn u32s(bytes: &[u8]) -> Vec<u32> {
        bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }

    /// Patch-like face colours: the face's centroid binned into a 3×3×3 grid.
    fn binned_colours(mesh: &TriMesh) -> Vec<[u8; 3]> {
        let (lo, hi) = mesh
            .positions()
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(l, h), p| {
                (l.min(*p), h.max(*p))
            });
        let palette = palette();
        (0..mesh.n_faces() as u32)
            .map(|f| {
                let [a, b, c] = mesh.triangle_positions(f);
                let t = ((a + b + c) / 3.0 - lo) / (hi - lo).max(DVec3::splat(1e-12));
                let bin = (t * 3.0).floor().clamp(DVec3::ZERO, DVec3::splat(2.0));
                let id = (bin.x + 3.0 * bin.y + 9.0 * bin.z) as usize;
                palette[id % palette.len()]
            })
            .collect()
    }

    /// Saturated, distinct colours, like the patch colours.
    fn palette() -> Vec<[u8; 3]> {
        (0..27)
            .map(|i| {
                let h = (i as f64 * 0.618_034).fract() * 6.0;
                let x = 1.0 - (h % 2.0 - 1.0).abs();
                let (r, g, b) = match h as u32 {
                    0 => (1.0, x, 0.0),
                    1 => (x, 1.0, 0.0),
                    2 => (0.0, 1.0, x),
                    3 => (0.0, x, 1.0),
                    4 => (x, 0.0, 1.0),
                    _ => (1.0, 0.0, x),
                };
                let v = if i % 2 == 0 { 0.95 } else { 0.75 };
                let c = |u: f64| (40.0 + (v * 255.0 - 40.0) * u) as u8;
                [c(r), c(g), c(b)]
            })
            .collect()
    }

    fn sample_report() -> Report {
        let mut report = Report::new();
        report.input = Some(dualloops::report::InputReport {
            path: "odd </script><!-- {{SCENE_JSON}} path.obj".into(),
            faces: 320,
            ..Default::default()
        });
        report.timings_s.total = Some(1.25);
        report
    }

    struct Owned {
        mesh: TriMesh,
        colours: Vec<[u8; 3]>,
        arcs: Vec<Vec<DVec3>>,
        nodes: Vec<DVec3>,
        singularities: Vec<(DVec3, i32)>,
        quad_positions: Vec<DVec3>,
        quads: Vec<[u32; 4]>,
        report: Report,
    }

    impl Owned {
        fn scene(&self, with_quads: bool) -> ViewScene<'_> {
            ViewScene {
                mesh: &self.mesh,
                face_colours: &self.colours,
                arcs: &self.arcs,
                nodes: &self.nodes,
                singularities: &self.singularities,
                quads: with_quads.then_some((&self.quad_positions[..], &self.quads[..])),
                report: &self.report,
            }
        }
    }

    fn small() -> Owned {
        let mesh = shapes::icosphere(2.0, 2);
        let colours = binned_colours(&mesh);
        let p = |i: usize| mesh.positions()[i];
        Owned {
            arcs: vec![vec![p(0), p(1), p(2)], vec![p(3), p(4)], vec![]],
            nodes: vec![p(5), p(6), p(7), p(8)],
            singularities: vec![(p(9), 1), (p(10), -1), (p(11), 2)],
            quad_positions: vec![p(0), p(1), p(2), p(3), p(4)],
            quads: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
            colours,
            mesh,
            report: sample_report(),
        }
    }

    #[test]
    fn page_loads_nothing_from_the_network() {
        let owned = small();
        let page = String::from_utf8(view_html(&owned.scene(true)).unwrap()).unwrap();
        for bad in [
            "http://",
            "https://",
            "src=\"http",
            "fetch(",
            "XMLHttpRequest",
            "<link",
        ] {
            assert!(!page.contains(bad), "page contains {bad:?}");
        }
        assert!(
            !TEMPLATE.contains("src="),
            "the template loads no script or image"
        );
    }

    #[test]
    fn embedded_report_is_the_report() {
        let owned = small();
        let page = String::from_utf8(view_html(&owned.scene(false)).unwrap()).unwrap();
        // The path's `</script>` must not end the block early.
        assert_eq!(page.matches("</script>").count(), 3);
        let embedded: serde_json::Value =
            serde_json::from_str(json_block(&page, "report")).unwrap();
        assert_eq!(embedded, serde_json::to_value(&owned.report).unwrap());
        assert_eq!(
            embedded["input"]["path"],
            "odd </script><!-- {{SCENE_JSON}} path.obj"
        );
        let scene: serde_json::Value = serde_json::from_str(json_block(&page, "scene")).unwrap();
        assert!(scene["quads"].is_null());
    }

    #[test]
    fn scene_decodes_back() {
        let owned = small();
        let page = String::from_utf8(view_html(&owned.scene(true)).unwrap()).unwrap();
        let s: serde_json::Value = serde_json::from_str(json_block(&page, "scene")).unwrap();
        let mesh = &owned.mesh;
        let vec3 = |v: &serde_json::Value| {
            let c: Vec<f64> = v
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            DVec3::from_slice(&c)
        };
        let (min, size) = (vec3(&s["box_min"]), vec3(&s["box_size"]));
        let points = |v: &serde_json::Value| -> Vec<DVec3> {
            u16s(&decode(v))
                .chunks_exact(3)
                .map(|q| min + DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) / 65535.0 * size)
                .collect()
        };
        let close = |a: &[DVec3], b: &[DVec3]| {
            assert_eq!(a.len(), b.len());
            let tol = size.max_element() / 65535.0;
            for (x, y) in a.iter().zip(b) {
                assert!((*x - *y).abs().max_element() <= tol, "{x} vs {y}");
            }
        };

        let surf = &s["surface"];
        assert_eq!(surf["triangles"], mesh.n_faces());
        assert_eq!(surf["vertices"], mesh.n_vertices());
        close(&points(&surf["positions"]), mesh.positions());
        let tris = u32s(&decode(&surf["indices"]));
        assert_eq!(tris.len(), 3 * mesh.n_faces());
        assert_eq!(tris[..3], mesh.triangle(0));
        let colours = decode(&surf["colours"]);
        assert_eq!(colours, owned.colours.concat());

        let arcs = &s["arcs"];
        assert_eq!(arcs["count"], 3);
        assert_eq!(u32s(&decode(&arcs["offsets"])), [0, 3, 5, 5]);
        close(&points(&arcs["positions"]), &owned.arcs.concat());

        assert_eq!(s["nodes"]["count"], 4);
        close(&points(&s["nodes"]["positions"]), &owned.nodes);

        let sing = &s["singularities"];
        assert_eq!(sing["count"], 3);
        let idx: Vec<i32> = u32s(&decode(&sing["indices"]))
            .into_iter()
            .map(|u| u as i32)
            .collect();
        assert_eq!(idx, [1, -1, 2]);
        let pos: Vec<DVec3> = owned.singularities.iter().map(|s| s.0).collect();
        close(&points(&sing["positions"]), &pos);

        let quads = &s["quads"];
        assert_eq!(quads["count"], 2);
        assert_eq!(quads["vertices"], 5);
        assert_eq!(u32s(&decode(&quads["indices"])), [0, 1, 2, 3, 1, 2, 3, 4]);
        close(&points(&quads["positions"]), &owned.quad_positions);
    }

    #[test]
    fn degenerate_input_still_gives_a_page() {
        // A flat mesh (the builder refuses NaN positions), too few colours, and NaN,
        // infinite and huge points in the other layers.
        let positions = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X + DVec3::Y];
        let mesh = TriMesh::new(positions, vec![[0, 1, 2], [1, 3, 2]]).unwrap();
        let report = Report::new();
        let arcs = vec![
            vec![DVec3::splat(f64::INFINITY), DVec3::splat(f64::MAX)],
            vec![DVec3::NAN],
        ];
        let nodes = vec![DVec3::splat(-f64::MAX)];
        let singular = vec![(DVec3::splat(f64::NAN), 1)];
        let quads = vec![[0, 1, 7, 9]];
        let scene = ViewScene {
            mesh: &mesh,
            face_colours: &[],
            arcs: &arcs,
            nodes: &nodes,
            singularities: &singular,
            quads: Some((&[], &quads)),
            report: &report,
        };
        let page = String::from_utf8(view_html(&scene).unwrap()).unwrap();
        let s: serde_json::Value = serde_json::from_str(json_block(&page, "scene")).unwrap();
        for k in 0..3 {
            let size = s["box_size"][k].as_f64().unwrap();
            assert!(size.is_finite() && size > 0.0, "{s}");
            assert!(s["box_min"][k].as_f64().unwrap().is_finite());
        }
        // Missing colours are grey.
        assert_eq!(decode(&s["surface"]["colours"]), [180; 6]);
        // The flat mesh alone: z gets the longest side, centred on the plane.
        let qbox = QuantBox::around(mesh.positions());
        assert_eq!(qbox.size, DVec3::ONE);
        assert_eq!(qbox.min.z, -0.5);
        // Nothing at all: an empty box still has positive sides.
        let qbox = QuantBox::around(std::iter::empty());
        assert_eq!(qbox.size, DVec3::ONE);
        let one = [DVec3::new(3.0, 4.0, 5.0)];
        let qbox = QuantBox::around(&one);
        assert_eq!(qbox.size, DVec3::ONE);
        assert_eq!(qbox.min + 0.5 * qbox.size, one[0]);
        assert!(!qbox.encode(&[DVec3::NAN]).is_empty());
    }

    #[test]
    fn output_is_deterministic() {
        let owned = small();
        let a = view_html(&owned.scene(true)).unwrap();
        let b = view_html(&owned.scene(true)).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn hundred_thousand_triangles_stay_small() {
        // 20 · 71² = 100 820 triangles.
        let mesh = shapes::geodesic_sphere(1.0, 71);
        assert!(mesh.n_faces() > 100_000);
        let colours = binned_colours(&mesh);
        // Arcs along every 50th vertex run, as a generous stand-in for a layout's.
        let arcs: Vec<Vec<DVec3>> = mesh.positions().chunks(50).map(|c| c.to_vec()).collect();
        let nodes: Vec<DVec3> = mesh.positions().iter().step_by(100).copied().collect();
        let report = Report::new();
        let scene = ViewScene {
            mesh: &mesh,
            face_colours: &colours,
            arcs: &arcs,
            nodes: &nodes,
            singularities: &[],
            quads: None,
            report: &report,
        };
        let page = view_html(&scene).unwrap();
        eprintln!(
            "view.html for {} triangles: {} bytes",
            mesh.n_faces(),
            page.len()
        );
        assert!(page.len() < 15_000_000, "{} bytes", page.len());
    }

    /// Writes a demo page to `$DUALLOOPS_VIEW_OUT` (for `scripts/check_view.py`): a torus
    /// with patch-like colours, arcs where the colours change, nodes where three meet,
    /// singularities of both signs and (with `DUALLOOPS_VIEW_QUADS` set) a coarse quad grid.
    #[test]
    #[ignore]
    fn write_demo_view() {
        let Some(out) = std::env::var_os("DUALLOOPS_VIEW_OUT") else {
            return;
        };
        let (big, small_r) = (1.0, 0.4);
        // DUALLOOPS_VIEW_BIG: 100 800 triangles, to time the page at the size bound.
        let (n_major, n_minor) = match std::env::var_os("DUALLOOPS_VIEW_BIG") {
            Some(_) => (400, 126),
            None => (96, 40),
        };
        let mesh = shapes::torus(big, small_r, n_major, n_minor);
        let colours = binned_colours(&mesh);
        // Arcs: the mesh edges between faces of different colours.
        let mut arcs = Vec::new();
        let mut vertex_colours: Vec<Vec<[u8; 3]>> = vec![Vec::new(); mesh.n_vertices()];
        for (f, colour) in colours.iter().enumerate() {
            for v in mesh.triangle(f as u32) {
                let list = &mut vertex_colours[v as usize];
                if !list.contains(colour) {
                    list.push(*colour);
                }
            }
        }
        for f in 0..mesh.n_faces() {
            let t = mesh.triangle(f as u32);
            for k in 0..3 {
                let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
                if a < b && vertex_colours[a].len() > 1 && vertex_colours[b].len() > 1 {
                    arcs.push(vec![mesh.positions()[a], mesh.positions()[b]]);
                }
            }
        }
        let nodes: Vec<DVec3> = (0..mesh.n_vertices())
            .filter(|&v| vertex_colours[v].len() >= 3)
            .map(|v| mesh.positions()[v])
            .collect();
        let singularities: Vec<(DVec3, i32)> = (0..8)
            .map(|i| {
                let u = std::f64::consts::TAU * i as f64 / 8.0;
                let v = if i % 2 == 0 {
                    0.0
                } else {
                    std::f64::consts::PI
                };
                let ring = big + small_r * f64::cos(v);
                let p = DVec3::new(ring * u.cos(), ring * u.sin(), small_r * v.sin());
                (p, if i % 2 == 0 { -1 } else { 1 })
            })
            .collect();
        let (nu, nv) = (24usize, 10usize);
        let mut quad_positions = Vec::new();
        for j in 0..nv {
            for i in 0..nu {
                let u = std::f64::consts::TAU * i as f64 / nu as f64;
                let v = std::f64::consts::TAU * j as f64 / nv as f64;
                let ring = big + small_r * v.cos();
                quad_positions.push(DVec3::new(
                    ring * u.cos(),
                    ring * u.sin(),
                    small_r * v.sin(),
                ));
            }
        }
        let at = |i: usize, j: usize| ((j % nv) * nu + i % nu) as u32;
        let quads: Vec<[u32; 4]> = (0..nv)
            .flat_map(|j| {
                (0..nu).map(move |i| [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)])
            })
            .collect();
        let mut report = sample_report();
        if let Some(input) = &mut report.input {
            input.path = "demo torus (test data)".into();
            input.faces = mesh.n_faces();
        }
        let scene = ViewScene {
            mesh: &mesh,
            face_colours: &colours,
            arcs: &arcs,
            nodes: &nodes,
            singularities: &singularities,
            quads: std::env::var_os("DUALLOOPS_VIEW_QUADS")
                .is_some()
                .then_some((&quad_positions[..], &quads[..])),
            report: &report,
        };
        std::fs::write(out, view_html(&scene).unwrap()).unwrap();
    }
}
