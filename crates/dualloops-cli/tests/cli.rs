//! The `dualloops` binary as a user meets it: exit codes, messages, `--json`, and
//! `info` confirmed by the independent checker `shared/tools/mesh_stats.py`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dualloops(args: &[&str]) -> Output {
    dualloops_in(&std::env::temp_dir(), args)
}

/// Runs the binary with `dir` as the working folder (where `dualloops-out/` goes).
fn dualloops_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dualloops"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The shared meshes: `DUALLOOPS_MESHES` if set (and then it must exist), else the
/// folder beside the checkout if there is one.
fn meshes_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("DUALLOOPS_MESHES") {
        let dir = PathBuf::from(dir);
        assert!(
            dir.is_dir(),
            "DUALLOOPS_MESHES={} is missing",
            dir.display()
        );
        return Some(dir);
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes");
    dir.is_dir().then_some(dir)
}

fn write_temp(name: &str, contents: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, contents).unwrap();
    (dir, path)
}

/// Three triangles on one edge: non-manifold, refused.
const NON_MANIFOLD: &str =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n";

const OCTAHEDRON: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

#[test]
fn info_on_the_demo_surface_succeeds() {
    let out = dualloops(&["info"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("genus"), "{text}");
    assert!(text.contains("closed                yes"), "{text}");
}

#[test]
fn info_json_has_the_contract_shape_and_nothing_else_on_stdout() {
    let (_dir, path) = write_temp("octahedron.obj", OCTAHEDRON.as_bytes());
    let out = dualloops(&["info", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(json["version"], 2);
    let input = &json["input"];
    assert_eq!(input["vertices"], 6);
    assert_eq!(input["faces"], 8);
    assert_eq!(input["edges"], 12);
    assert_eq!(input["genus"], 0);
    assert_eq!(input["euler_characteristic"], 2);
    assert_eq!(input["boundary_loops"], 0);
    // Adjacent octahedron faces meet at 109.47°: their normals differ by 70.53° > 60°.
    assert_eq!(input["sharp_edges"], 12);
    assert!(input["feature_curves"].is_null());
    for key in [
        "params",
        "field",
        "loops",
        "arrangement",
        "layout",
        "quad_mesh",
    ] {
        assert!(
            json[key].is_null(),
            "{key} must be null before its stage exists"
        );
    }
    assert!(json["timings_s"]["load"].as_f64().unwrap() >= 0.0);
    assert!(json["timings_s"]["field"].is_null());
    assert_eq!(json["info"]["components"], 1);
    assert_eq!(json["info"]["repairs"]["faces_reoriented"], 0);
}

#[test]
fn info_reports_repairs() {
    // Face 2 flipped, a duplicate face and an unreferenced vertex.
    let text = OCTAHEDRON.replace("f 3 2 5", "f 2 3 5") + "f 1 3 5\nv 9 9 9\n";
    let (_dir, path) = write_temp("messy.obj", text.as_bytes());
    let out = dualloops(&["info", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let repairs = &json["info"]["repairs"];
    assert_eq!(repairs["faces_reoriented"], 1);
    assert_eq!(repairs["duplicate_faces_removed"], 1);
    assert_eq!(repairs["unreferenced_vertices_removed"], 1);
    assert_eq!(json["input"]["vertices"], 6);
}

#[test]
fn bad_input_exits_2_with_one_clear_line() {
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.obj", Vec::new(), "empty"),
        (
            "nan.obj",
            b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n".to_vec(),
            "line 3",
        ),
        (
            "range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n".to_vec(),
            "line 4",
        ),
        ("junk.ply", b"\x00\x01garbage".to_vec(), "junk.ply"),
        ("mesh.xyz", b"1 2 3".to_vec(), "unsupported"),
        (
            "nonmanifold.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n".to_vec(),
            "3 faces",
        ),
    ];
    for (name, bytes, needle) in cases {
        let (_dir, path) = write_temp(name, &bytes);
        let out = dualloops(&["info", path.to_str().unwrap()]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.starts_with("error: "), "{name}: {err}");
        assert!(err.contains(needle), "{name}: expected {needle:?} in {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(out.stdout.is_empty());
    }
    let out = dualloops(&["info", "/nonexistent/mesh.obj"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("/nonexistent/mesh.obj"));
}

#[test]
fn bad_usage_exits_2() {
    for args in [
        &["layout", "x.obj", "--alpha", "0.5"][..],
        &["layout", "x.obj", "--features", "banana"],
        &["layout", "x.obj", "--threads", "0"],
        &["layout", "x.obj", "--edge-length", "-1"],
        &["layout", "x.obj", "--scale", "0"],
        &["layout", "x.obj", "--scale", "-2%"],
        &["layout", "x.obj", "--scale", "big"],
        &["layout", "x.obj", "--patches", "0"],
        &["layout", "x.obj", "--scale", "2%", "--patches", "50"],
        &["frobnicate", "--nope"],
        &["bench"],
    ] {
        let out = dualloops(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
    assert_eq!(dualloops(&["--help"]).status.code(), Some(0));
}

/// The files of a layout run, besides `report.json`.
const LAYOUT_FILES: [&str; 6] = [
    "loops.obj",
    "layout.obj",
    "patches.ply",
    "singularities.obj",
    "preview.png",
    "view.html",
];

/// The files in `dir` (none if it does not exist).
fn files_in(dir: &Path) -> Vec<PathBuf> {
    match std::fs::read_dir(dir) {
        Ok(entries) => entries.map(|e| e.unwrap().path()).collect(),
        Err(_) => Vec::new(),
    }
}

#[test]
fn layout_refuses_bad_input_and_writes_nothing() {
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("fan.obj", NON_MANIFOLD.as_bytes().to_vec(), "non-manifold"),
        (
            "nan.obj",
            b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n".to_vec(),
            "line 3",
        ),
        (
            "junk.ply",
            b"ply\nformat ascii 1.0\nelement".to_vec(),
            "junk.ply",
        ),
    ];
    for (name, bytes, needle) in cases {
        let (dir, path) = write_temp(name, &bytes);
        for existing in [false, true] {
            let out_dir = dir.path().join(format!("out-{existing}"));
            if existing {
                std::fs::create_dir(&out_dir).unwrap();
            }
            let out = dualloops_in(
                dir.path(),
                &[
                    "layout",
                    path.to_str().unwrap(),
                    "-o",
                    out_dir.to_str().unwrap(),
                ],
            );
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{name}: {err}");
            assert!(err.starts_with("error: "), "{name}: {err}");
            assert!(err.contains(needle), "{name}: expected {needle:?} in {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
            assert!(out.stdout.is_empty(), "{name}");
            assert!(files_in(&out_dir).is_empty(), "{name}: files were written");
        }
        // Nor in the default folder of the working directory.
        assert!(!dir.path().join("dualloops-out").exists(), "{name}");
    }
}

/// The per-face `patch` ids of a `patches.ply` as the CLI writes it (binary little
/// endian; the library's readers keep only the geometry).
fn ply_face_patches(bytes: &[u8]) -> Vec<i32> {
    let end = b"end_header\n";
    let header_len = bytes
        .windows(end.len())
        .position(|w| w == end)
        .expect("a PLY header")
        + end.len();
    let header = std::str::from_utf8(&bytes[..header_len]).unwrap();
    assert!(
        header.contains("format binary_little_endian 1.0\n"),
        "{header}"
    );
    let count = |element: &str| -> usize {
        header
            .lines()
            .find_map(|l| l.strip_prefix(&format!("element {element} ")))
            .unwrap_or_else(|| panic!("no {element} element in {header}"))
            .parse()
            .unwrap()
    };
    let properties = |element: &str| -> Vec<&str> {
        header
            .lines()
            .skip_while(|l| !l.starts_with(&format!("element {element} ")))
            .skip(1)
            .take_while(|l| l.starts_with("property "))
            .collect()
    };
    assert_eq!(
        properties("vertex"),
        [
            "property double x",
            "property double y",
            "property double z"
        ]
    );
    assert_eq!(
        properties("face"),
        [
            "property list uchar int vertex_indices",
            "property int patch",
            "property uchar red",
            "property uchar green",
            "property uchar blue",
        ]
    );
    let (vertices, faces) = (count("vertex"), count("face"));
    // A face record: the list (count byte and three ints), the patch id, the colour.
    const FACE: usize = 1 + 12 + 4 + 3;
    let body = &bytes[header_len + 24 * vertices..];
    assert_eq!(body.len(), FACE * faces, "PLY body size");
    body.chunks_exact(FACE)
        .map(|r| {
            assert_eq!(r[0], 3, "a triangle");
            i32::from_le_bytes(r[13..17].try_into().unwrap())
        })
        .collect()
}

/// The faces of the demo surface's cross-field mesh (the field may split a few edges):
/// `field.obj` has two segments per face.
fn demo_field_faces(dir: &Path) -> usize {
    let out_dir = dir.join("field-out");
    let out = dualloops(&["field", "-o", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let field = std::fs::read_to_string(out_dir.join("field.obj")).unwrap();
    field.lines().filter(|l| l.starts_with("l ")).count() / 2
}

#[test]
fn layout_on_the_demo_writes_every_file_and_a_valid_layout() {
    // No input: the demo surface, written to ./dualloops-out/.
    let dir = tempfile::tempdir().unwrap();
    let out = dualloops_in(dir.path(), &["--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let out_dir = dir.path().join("dualloops-out");
    for name in LAYOUT_FILES.iter().chain(&["report.json"]) {
        assert!(out_dir.join(name).is_file(), "{name} is missing");
    }
    let on_disk: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["layout"], on_disk["layout"]);
    assert_eq!(json["loops"], on_disk["loops"]);

    assert_eq!(json["params"]["alpha"], 30.0);
    assert!(json["params"]["feature_angle_deg"].is_null());
    assert_eq!(json["arrangement"]["all_regions_discs"], true);
    assert_eq!(json["arrangement"]["unseparated_singularity_pairs"], 0);
    let layout = &json["layout"];
    assert_eq!(layout["valid"], true, "{layout}");
    assert_eq!(layout["all_patches_quads"], true, "{layout}");
    assert_eq!(
        layout["euler_characteristic"],
        json["input"]["euler_characteristic"]
    );
    assert!(layout["feature_coverage"].is_null());
    assert!(layout["uncovered_features"].is_null());
    let count = |key: &str| layout[key].as_u64().unwrap_or_else(|| panic!("{key}"));
    let (nodes, arcs, patches) = (count("nodes"), count("arcs"), count("patches"));
    assert!(patches > 0 && arcs > 0 && nodes > 0, "{layout}");
    assert!(count("irregular_nodes") <= nodes);
    // Every patch has four arcs and every arc two patches beside it.
    assert_eq!(4 * patches, 2 * arcs, "{layout}");
    // One node per region, one patch per intersection, one arc per segment.
    assert_eq!(nodes, json["arrangement"]["regions"].as_u64().unwrap());
    assert_eq!(
        patches,
        json["arrangement"]["intersections"].as_u64().unwrap()
    );
    assert_eq!(arcs, json["arrangement"]["segments"].as_u64().unwrap());
    for key in [
        "arc_field_deviation_deg_mean",
        "corner_angle_deviation_deg_mean",
    ] {
        let deg = layout[key].as_f64().unwrap_or_else(|| panic!("{key}"));
        assert!((0.0..180.0).contains(&deg), "{key} = {deg}");
    }
    assert!(json["timings_s"]["primal"].as_f64().unwrap() >= 0.0);

    // loops.obj holds one closed polyline per loop.
    let loops = json["loops"]["count"].as_u64().unwrap();
    assert!(loops > 0);
    let obj = std::fs::read_to_string(out_dir.join("loops.obj")).unwrap();
    assert_eq!(
        obj.lines().filter(|l| l.starts_with("o loop_")).count() as u64,
        loops
    );
    assert_eq!(
        obj.lines().filter(|l| l.starts_with("l ")).count() as u64,
        loops
    );
    for line in obj.lines().filter(|l| l.starts_with("l ")) {
        let ids: Vec<&str> = line.split_whitespace().skip(1).collect();
        assert!(
            ids.len() >= 4 && ids.first() == ids.last(),
            "closed: {line}"
        );
    }

    // layout.obj: a group per patch, an `l` per arc, on the refined surface.
    let layout_obj_path = out_dir.join("layout.obj");
    let obj = std::fs::read_to_string(&layout_obj_path).unwrap();
    let groups: Vec<&str> = obj.lines().filter(|l| l.starts_with("g ")).collect();
    assert_eq!(groups.len() as u64, patches, "every face is in a patch");
    for (i, g) in groups.iter().enumerate() {
        assert_eq!(*g, format!("g patch_{i}"));
    }
    assert_eq!(obj.lines().filter(|l| *l == "o arcs").count(), 1);
    let polylines: Vec<&str> = obj.lines().filter(|l| l.starts_with("l ")).collect();
    assert_eq!(polylines.len() as u64, arcs);
    let soup = dualloops::mesh::io::read_soup(&layout_obj_path).expect("layout.obj reads back");
    for line in &polylines {
        let ids: Vec<usize> = line
            .split_whitespace()
            .skip(1)
            .map(|i| i.parse().unwrap())
            .collect();
        assert!(ids.len() >= 2, "{line}");
        assert!(ids.iter().all(|&i| (1..=soup.positions.len()).contains(&i)));
    }
    // The refined surface is the field's surface with every triangle split in four.
    let refined_faces = 4 * demo_field_faces(dir.path());
    assert_eq!(soup.triangles.len(), refined_faces);
    let refined = dualloops::mesh::io::load(&layout_obj_path).expect("a valid surface");
    assert_eq!(
        refined.mesh.euler_characteristic(),
        json["input"]["euler_characteristic"].as_i64().unwrap()
    );
    assert_eq!(refined.mesh.n_faces(), refined_faces, "nothing to repair");

    // patches.ply: the same surface, a patch id per face.
    let ply_path = out_dir.join("patches.ply");
    let ply = dualloops::mesh::io::read_soup(&ply_path).expect("patches.ply reads back");
    assert_eq!(ply.triangles.len(), refined_faces);
    // (layout.obj's vertices after its triangles are the arcs' and nodes' own points.)
    let surface_vertices = obj
        .lines()
        .take_while(|l| *l != "o arcs")
        .filter(|l| l.starts_with("v "))
        .count();
    assert_eq!(ply.positions.len(), surface_vertices);
    let ids = ply_face_patches(&std::fs::read(&ply_path).unwrap());
    assert_eq!(ids.len(), refined_faces);
    let mut seen = vec![false; patches as usize];
    for &p in &ids {
        assert!((0..patches as i32).contains(&p), "patch id {p}");
        seen[p as usize] = true;
    }
    assert!(seen.iter().all(|&s| s), "every patch has faces");
    // The faces of group patch_N in layout.obj are those with id N in patches.ply.
    let mut group_of_face = Vec::new();
    let mut group = -1;
    for line in obj.lines() {
        if let Some(name) = line.strip_prefix("g patch_") {
            group = name.parse().unwrap();
        } else if line.starts_with("f ") {
            group_of_face.push(group);
        }
    }
    let mut by_obj = group_of_face.clone();
    let mut by_ply = ids.clone();
    by_obj.sort_unstable();
    by_ply.sort_unstable();
    assert_eq!(by_obj, by_ply, "the same patch sizes in both files");
    // The nodes, as points.
    assert_eq!(obj.lines().filter(|l| *l == "o nodes").count(), 1);
    let points = obj.lines().filter(|l| l.starts_with("p ")).count() as u64;
    assert_eq!(points, nodes);

    let png = std::fs::read(out_dir.join("preview.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    // view.html: self-contained, and it holds the report.
    let html = std::fs::read_to_string(out_dir.join("view.html")).unwrap();
    assert!(!html.contains("src=\"http") && !html.contains("fetch("));
    assert_eq!(view_report(&html), on_disk);
}

/// The report embedded in a `view.html`.
fn view_report(html: &str) -> serde_json::Value {
    let start = r#"<script type="application/json" id="report">"#;
    let from = html.find(start).expect("view.html embeds the report") + start.len();
    let to = from
        + html[from..]
            .find("</script>")
            .expect("the report's block ends");
    serde_json::from_str(&html[from..to]).expect("the embedded report is JSON")
}

/// The arcs of a `layout.obj` (its `l` lines) as point lists.
fn obj_arcs(obj: &str) -> Vec<Vec<[f64; 3]>> {
    let vertices: Vec<[f64; 3]> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            [c[0], c[1], c[2]]
        })
        .collect();
    obj.lines()
        .filter_map(|l| l.strip_prefix("l "))
        .map(|l| {
            l.split_whitespace()
                .map(|t| vertices[t.parse::<usize>().unwrap() - 1])
                .collect()
        })
        .collect()
}

/// The mean turning angle at the interior points of `arcs`, degrees.
fn turning_of(arcs: &[Vec<[f64; 3]>]) -> f64 {
    let (mut sum, mut count) = (0.0, 0);
    let len = |d: &[f64; 3]| d.iter().map(|x| x * x).sum::<f64>().sqrt();
    for arc in arcs {
        let seg: Vec<[f64; 3]> = arc
            .windows(2)
            .map(|w| [0, 1, 2].map(|k| w[1][k] - w[0][k]))
            .filter(|d| len(d) > 0.0)
            .collect();
        for w in seg.windows(2) {
            let dot: f64 = (0..3).map(|k| w[0][k] * w[1][k]).sum();
            let cos = (dot / (len(&w[0]) * len(&w[1]))).clamp(-1.0, 1.0);
            sum += cos.acos().to_degrees();
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        sum / f64::from(count)
    }
}

/// Runs `args` (with `--json` and `-o FOLDER`) in `dir`, which must succeed: its report
/// and the text of `file` in the output folder.
fn report_and_file(dir: &Path, args: &[&str], file: &str) -> (serde_json::Value, String) {
    let out = dualloops_in(dir, args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let folder = args[args.iter().position(|&a| a == "-o").unwrap() + 1];
    let text = std::fs::read_to_string(dir.join(folder).join(file)).unwrap();
    (report, text)
}

#[test]
fn the_delivered_layout_is_the_optimized_one_unless_no_optimize() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| report_and_file(dir.path(), args, "layout.obj");
    let args = ["--json", "--patches", "20", "--quiet"];
    let (optimized, opt_obj) = run(&[&args[..], &["-o", "opt"]].concat());
    let (initial, init_obj) = run(&[&args[..], &["--no-optimize", "-o", "init"]].concat());
    assert_eq!(optimized["params"]["optimized"], true);
    assert_eq!(initial["params"]["optimized"], false);
    // The same layout either way: only its geometry differs.
    for key in ["nodes", "arcs", "patches", "valid", "irregular_nodes"] {
        assert_eq!(optimized["layout"][key], initial["layout"][key], "{key}");
    }
    assert_eq!(optimized["layout"]["valid"], true);
    // The initial embedding's measures are in layout.initial either way, and are the
    // delivered ones with --no-optimize.
    let (l, i) = (&initial["layout"], &initial["layout"]["initial"]);
    for key in [
        "arc_field_deviation_deg_mean",
        "corner_angle_deviation_deg_mean",
        "arc_turning_deg_mean",
    ] {
        assert_eq!(l[key], i[key], "{key}");
        assert_eq!(optimized["layout"]["initial"][key], i[key], "{key}");
    }
    // The optimized arcs are smooth where the initial ones are staircases of edges,
    // and meet at their nodes nearer the ideal angles.
    let o = &optimized["layout"];
    let turning = |r: &serde_json::Value| r["arc_turning_deg_mean"].as_f64().unwrap();
    let corner = |r: &serde_json::Value| r["corner_angle_deviation_deg_mean"].as_f64().unwrap();
    assert!(turning(o) < 5.0 && turning(o) < turning(l), "{o}");
    assert!(corner(o) < corner(l), "{o}");
    // arc_turning_deg_mean is that of the arcs as written (whose coordinates are
    // rounded, the report's are not).
    for (obj, report) in [(&opt_obj, o), (&init_obj, l)] {
        let mean = turning_of(&obj_arcs(obj));
        assert!((mean - turning(report)).abs() < 0.05, "{mean} {report}");
    }
}

#[test]
fn layout_options_take_effect() {
    let dir = tempfile::tempdir().unwrap();
    // Other parameters may give a layout that is not valid: that is exit 1 after
    // everything was written and printed, which is enough here.
    let run = |args: &[&str]| -> serde_json::Value {
        let out = dualloops_in(dir.path(), args);
        let err = stderr(&out);
        let invalid = out.status.code() == Some(1) && err.contains("layout is not valid");
        assert!(out.status.success() || invalid, "{args:?}: {err}");
        serde_json::from_slice(&out.stdout).expect("stdout is JSON")
    };
    let plain = run(&["--json", "-o", "plain", "--quiet"]);
    // --alpha takes effect: a different anisotropy gives different loops.
    let alpha3 = run(&["--json", "--alpha", "3", "-o", "alpha3"]);
    assert_eq!(alpha3["params"]["alpha"], 3.0);
    assert_ne!(alpha3["loops"]["total_cost"], plain["loops"]["total_cost"]);
    let features = run(&["layout", "--json", "--features", "40", "-o", "features"]);
    assert_eq!(features["params"]["feature_angle_deg"], 40.0);
    assert_eq!(features["params"]["alpha"], 30.0);
    // Without --json nothing goes to stdout, and --quiet silences stderr.
    let out = dualloops_in(dir.path(), &["-o", "quiet", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
    assert!(dir.path().join("quiet/layout.obj").is_file());
    // --extra-loops reports what it added and removed, and never makes the layout
    // follow the field worse.
    let extra = run(&["--json", "--extra-loops", "-o", "extra"]);
    let added = extra["loops"]["extra_added"].as_u64().unwrap();
    let removed = extra["loops"]["extra_removed"].as_u64().unwrap();
    assert_eq!(
        extra["loops"]["count"].as_u64().unwrap(),
        plain["loops"]["count"].as_u64().unwrap() + added - removed
    );
    assert_eq!(extra["layout"]["valid"], plain["layout"]["valid"]);
    // Of the loops' own layout: the initial embedding.
    let dev = |r: &serde_json::Value| {
        r["layout"]["initial"]["arc_field_deviation_deg_mean"]
            .as_f64()
            .unwrap()
    };
    assert!(
        dev(&extra) <= dev(&plain),
        "{} > {}",
        dev(&extra),
        dev(&plain)
    );
    assert_eq!(plain["loops"]["extra_added"], 0);
    assert!(dir.path().join("extra/layout.obj").is_file());
    // --scale in model units and in percent of the diagonal: the report gives the
    // length used, the default included.
    let diagonal = plain["params"]["scale"].as_f64().unwrap() / 0.02;
    let absolute = run(&["--json", "--scale", "0.05", "-o", "scale", "--quiet"]);
    assert_eq!(absolute["params"]["scale"], 0.05);
    let percent = run(&["--json", "--scale", "4%", "-o", "percent", "--quiet"]);
    let used = percent["params"]["scale"].as_f64().unwrap();
    assert!((used - 0.04 * diagonal).abs() < 1e-12 * diagonal, "{used}");
    assert_eq!(plain["params"]["target_patches"], serde_json::Value::Null);
    assert_eq!(plain["params"]["optimized"], true);
}

/// The shared meshes' `dualloops bench --json` reports, by file stem.
fn bench_reports(names: &[&str]) -> Option<Vec<(String, serde_json::Value)>> {
    let dir = meshes_dir()?;
    let files: Vec<String> = names
        .iter()
        .map(|n| dir.join(format!("{n}.obj")).to_string_lossy().into_owned())
        .collect();
    let mut args = vec!["bench", "--json"];
    args.extend(files.iter().map(String::as_str));
    let out = dualloops(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let reports: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    Some(names.iter().map(|n| n.to_string()).zip(reports).collect())
}

/// The paper's seven models among the shared meshes (their counts are
/// [`dualloops::report::PAPER_TABLE`]'s).
const PAPER_MODELS: [&str; 7] = [
    "3holes",
    "block",
    "fertility",
    "rockerarm",
    "joint",
    "elk",
    "botijo",
];

/// Models whose layouts still have more patches than the paper's, with the most
/// patches they may have: the test says when one gets there.
const MORE_PATCHES_THAN_THE_PAPER: [(&str, u64); 1] = [("elk", 125)];

/// Heavy tier (`.ci/run` runs it): at the default scale, every one of the paper's
/// models has a valid layout with at most 1.1 × the paper's singularities, and at most
/// its patches except where listed above.
#[test]
#[ignore = "heavy: the paper's seven models, minutes; run by .ci/run"]
fn the_papers_table() {
    let Some(reports) = bench_reports(&PAPER_MODELS) else {
        return;
    };
    for (name, report) in &reports {
        let paper = dualloops::report::paper_model(name).expect("a model of the paper's table");
        let (singularities, patches) = (paper.singularities as u64, paper.patches as u64);
        let ours_s = report["field"]["singularities"].as_u64().unwrap();
        let ours_p = report["layout"]["patches"].as_u64().unwrap();
        eprintln!(
            "{name}: singularities {ours_s} (paper {singularities}), patches {ours_p} (paper {patches})"
        );
        assert_eq!(report["layout"]["valid"], true, "{name}");
        assert!(
            10 * ours_s <= 11 * singularities,
            "{name}: {ours_s} singularities"
        );
        match MORE_PATCHES_THAN_THE_PAPER.iter().find(|r| r.0 == name) {
            Some(&(_, most)) => {
                assert!(
                    ours_p > patches,
                    "{name} now has the paper's patches: unlist it"
                );
                assert!(ours_p <= most, "{name}: {ours_p} patches");
            }
            None => assert!(ours_p <= patches, "{name}: {ours_p} patches"),
        }
    }
}

/// Heavy tier: a larger `--scale` gives fewer patches over four scales on three meshes,
/// as a trend: no scale gives more than the smallest, and the largest fewer. The count
/// is not monotone step by step (the issue asks that; not met yet): the greedy's loops
/// change chaotically with the singularities' positions, and rockerarm measured 50, 43,
/// 16, 27 patches at 1, 2, 4, 8 %.
#[test]
#[ignore = "heavy: twelve layout runs; run by .ci/run"]
fn a_larger_scale_gives_no_more_patches() {
    let Some(dir) = meshes_dir() else {
        return;
    };
    let out_dir = tempfile::tempdir().unwrap();
    for name in ["rockerarm", "fertility_9k", "bunny"] {
        let path = dir.join(format!("{name}.obj"));
        let patches: Vec<u64> = ["1%", "2%", "4%", "8%"]
            .iter()
            .map(|scale| {
                let out = dualloops_in(
                    out_dir.path(),
                    &[
                        "layout",
                        path.to_str().unwrap(),
                        "--scale",
                        scale,
                        "--json",
                        "--quiet",
                    ],
                );
                assert!(out.status.success(), "{name} at {scale}: {}", stderr(&out));
                let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
                assert_eq!(report["layout"]["valid"], true, "{name} at {scale}");
                report["layout"]["patches"].as_u64().unwrap()
            })
            .collect();
        eprintln!("{name}: patches at 1, 2, 4, 8 %: {patches:?}");
        assert!(
            patches.iter().all(|&p| p <= patches[0]),
            "{name}: {patches:?}"
        );
        assert!(patches[3] < patches[0], "{name}: the scale changes nothing");
    }
}

/// Heavy tier: `--patches N` lands within 25 % of N on rockerarm for the issue's 50,
/// 100 and 200, and says so in the report. Rockerarm's field has too few singularities
/// for 100 or 200 patches at any scale, so these are reached by the loops added to the
/// best scale's layout (`SeparationOptions::min_intersections`); its layout must stay
/// valid.
#[test]
#[ignore = "heavy: three scale searches; run by .ci/run"]
fn patches_finds_a_scale_for_the_count_asked() {
    let Some(dir) = meshes_dir() else {
        return;
    };
    let path = dir.join("rockerarm.obj");
    let out_dir = tempfile::tempdir().unwrap();
    for target in [50u64, 100, 200] {
        let t = target.to_string();
        let out = dualloops_in(
            out_dir.path(),
            &[
                "layout",
                path.to_str().unwrap(),
                "--patches",
                &t,
                "--json",
                "--quiet",
            ],
        );
        assert!(out.status.success(), "{target}: {}", stderr(&out));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let patches = report["layout"]["patches"].as_u64().unwrap();
        eprintln!(
            "rockerarm --patches {target}: {patches} at scale {}",
            report["params"]["scale"]
        );
        assert_eq!(report["params"]["target_patches"], target);
        assert_eq!(report["layout"]["valid"], true, "--patches {target}");
        assert!(
            4 * patches.abs_diff(target) <= target,
            "--patches {target} gave {patches}"
        );
    }
}

/// `--quad-mesh` writes quads.obj: all quads, grouped by patch, with the report's
/// counts; `--edge-length` halved gives about four times the quads.
#[test]
fn quad_mesh_is_written_and_agrees_with_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| report_and_file(dir.path(), args, "quads.obj");
    let (report, obj) = run(&["--json", "--quad-mesh", "-o", "q"]);
    let q = &report["quad_mesh"];
    let count = |prefix: &str| obj.lines().filter(|l| l.starts_with(prefix)).count();
    assert_eq!(count("v ") as u64, q["vertices"].as_u64().unwrap(), "{q}");
    assert_eq!(count("f ") as u64, q["faces"].as_u64().unwrap(), "{q}");
    assert_eq!(
        count("g patch_") as u64,
        report["layout"]["patches"].as_u64().unwrap()
    );
    let n = count("v ");
    for line in obj.lines().filter(|l| l.starts_with("f ")) {
        let ids: Vec<usize> = line[2..]
            .split_whitespace()
            .map(|t| t.split('/').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(ids.len(), 4, "{line}");
        assert!(ids.iter().all(|&i| i >= 1 && i <= n), "{line}");
    }
    for key in [
        "scaled_jacobian_min",
        "scaled_jacobian_mean",
        "arc_field_deviation_deg_mean",
        "corner_angle_deviation_deg_mean",
    ] {
        assert!(q[key].is_f64(), "{key}: {q}");
    }
    assert!(q["scaled_jacobian_mean"].as_f64().unwrap() > 0.5, "{q}");
    assert!(report["timings_s"]["quad_mesh"].is_f64());
    // The default edge length gives about half as many quads as input triangles.
    let faces = q["faces"].as_f64().unwrap();
    let triangles = report["input"]["faces"].as_f64().unwrap();
    assert!(
        (faces / (0.5 * triangles) - 1.0).abs() < 0.15,
        "{faces} quads for {triangles} triangles"
    );
    let (coarse, _) = run(&["--json", "--quad-mesh", "--edge-length", "0.1", "-o", "c"]);
    let (fine, _) = run(&["--json", "--quad-mesh", "--edge-length", "0.05", "-o", "f"]);
    let ratio = fine["quad_mesh"]["faces"].as_f64().unwrap()
        / coarse["quad_mesh"]["faces"].as_f64().unwrap();
    assert!(
        (ratio - 4.0).abs() <= 1.2,
        "halving the edge length: {ratio}× the quads"
    );
}

#[test]
fn layout_on_a_tiny_surface_finishes_or_says_why() {
    // The octahedron is coarse for a layout: it may fail, but only with exit 1 and one
    // line naming the stage, never with a panic.
    let (dir, path) = write_temp("closed.obj", OCTAHEDRON.as_bytes());
    let out = dualloops_in(dir.path(), &[path.to_str().unwrap(), "--json"]);
    let err = stderr(&out);
    assert!(!err.contains("internal error"), "{err}");
    match out.status.code() {
        Some(0) => {
            let json: serde_json::Value =
                serde_json::from_slice(&out.stdout).expect("stdout is JSON");
            assert_eq!(json["layout"]["valid"], true);
        }
        Some(1) => {
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            assert!(err.contains("stage failed"), "{err}");
        }
        code => panic!("exit {code:?}: {err}"),
    }
}

/// `info --json` agrees with the independent Python checker on every shared mesh.
#[test]
fn info_agrees_with_mesh_stats_py() {
    let Some(dir) = meshes_dir() else {
        eprintln!("shared meshes not found: skipped");
        return;
    };
    let checker = dir.join("../tools/mesh_stats.py");
    assert!(checker.is_file(), "{} is missing", checker.display());
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 20,
        "expected the shared meshes in {}",
        dir.display()
    );
    for file in files {
        let ours = dualloops(&["info", "--json", file.to_str().unwrap()]);
        assert!(
            ours.status.success(),
            "{}: {}",
            file.display(),
            stderr(&ours)
        );
        let ours: serde_json::Value = serde_json::from_slice(&ours.stdout).unwrap();
        let theirs = Command::new("python3")
            .arg(&checker)
            .arg("--json")
            .arg(&file)
            .output()
            .expect("python3 runs");
        assert!(theirs.status.success(), "{}", file.display());
        let theirs: serde_json::Value = serde_json::from_slice(&theirs.stdout).unwrap();
        let name = file.display();
        assert_eq!(ours["input"]["vertices"], theirs["V"], "{name}");
        assert_eq!(ours["input"]["faces"], theirs["F"], "{name}");
        assert_eq!(ours["input"]["edges"], theirs["E"], "{name}");
        assert_eq!(
            ours["input"]["euler_characteristic"], theirs["chi"],
            "{name}"
        );
        assert_eq!(ours["input"]["genus"], theirs["genus"], "{name}");
        assert_eq!(
            ours["input"]["boundary_loops"], theirs["boundary_loops"],
            "{name}"
        );
        assert_eq!(ours["info"]["components"], theirs["components"], "{name}");
        assert_eq!(ours["info"]["closed"], theirs["closed"], "{name}");
    }
}

#[test]
fn field_writes_its_files_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = dualloops(&["field", "-o", out_dir.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let on_disk: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["field"], on_disk["field"]);
    let chi = json["input"]["euler_characteristic"].as_f64().unwrap();
    assert_eq!(json["field"]["index_sum"].as_f64().unwrap(), chi);
    let n = json["field"]["singularities"].as_u64().unwrap();
    assert_eq!(
        json["field"]["positive"].as_u64().unwrap() + json["field"]["negative"].as_u64().unwrap(),
        n
    );
    let points = std::fs::read_to_string(out_dir.join("singularities.obj")).unwrap();
    assert_eq!(
        points.lines().filter(|l| l.starts_with("p ")).count() as u64,
        n
    );
    let field = std::fs::read_to_string(out_dir.join("field.obj")).unwrap();
    let faces = json["input"]["faces"].as_u64().unwrap();
    // Two segments per face (of the possibly refined mesh: at least the input's faces).
    assert!(field.lines().filter(|l| l.starts_with("l ")).count() as u64 >= 2 * faces);
    assert!(json["timings_s"]["field"].as_f64().unwrap() > 0.0);
    let png = std::fs::read(out_dir.join("preview.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bench_prints_a_row_per_mesh_with_every_column() {
    use dualloops::DVec3;
    use dualloops::mesh::{io::write_obj, shapes};

    let dir = tempfile::tempdir().unwrap();
    let sphere = dir.path().join("sphere.obj");
    let rounded = dir.path().join("rounded_box.obj");
    write_obj(&sphere, &shapes::icosphere(1.0, 2)).unwrap();
    write_obj(
        &rounded,
        &shapes::rounded_box(DVec3::new(2.0, 1.5, 1.0), 0.3, 8),
    )
    .unwrap();
    let files = [sphere.to_str().unwrap(), rounded.to_str().unwrap()];

    let out = dualloops_in(dir.path(), &["bench", files[0], files[1], "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let reports = json.as_array().expect("an array of reports");
    assert_eq!(reports.len(), 2);
    assert_eq!(reports[0]["input"]["faces"], 320);
    assert_eq!(reports[0]["field"]["index_sum"], 2.0);
    for r in reports {
        assert!(r["layout"]["patches"].is_u64(), "{r}");
        assert!(r["layout"]["valid"].is_boolean(), "{r}");
    }

    let out = dualloops_in(dir.path(), &["bench", files[0], files[1]]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let table = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 3, "{table}");
    let header: Vec<&str> = lines[0].split_whitespace().collect();
    assert_eq!(
        header,
        [
            "name",
            "faces",
            "singularities",
            "loops",
            "nodes",
            "patches",
            "valid",
            "seconds"
        ]
    );
    for (line, (name, report)) in lines[1..]
        .iter()
        .zip(["sphere.obj", "rounded_box.obj"].iter().zip(reports))
    {
        let row: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(row.len(), 8, "{line}");
        assert_eq!(row[0], *name, "{table}");
        let number = |i: usize| -> u64 {
            row[i]
                .parse()
                .unwrap_or_else(|_| panic!("column {} is {:?}", header[i], row[i]))
        };
        assert_eq!(number(1), report["input"]["faces"].as_u64().unwrap());
        assert_eq!(number(3), report["loops"]["count"].as_u64().unwrap());
        assert_eq!(number(4), report["layout"]["nodes"].as_u64().unwrap());
        assert_eq!(number(5), report["layout"]["patches"].as_u64().unwrap());
        assert_eq!(
            row[6],
            report["layout"]["valid"].as_bool().unwrap().to_string()
        );
        assert!(row[7].parse::<f64>().is_ok(), "{line}");
    }
}

/// A mesh that cannot be laid out gets an `error` row; the meshes after it still get
/// theirs, and the run then exits with that mesh's error (2: bad input).
#[test]
fn bench_goes_on_past_a_bad_mesh() {
    use dualloops::mesh::{io::write_obj, shapes};

    let dir = tempfile::tempdir().unwrap();
    let open = dir.path().join("open.obj");
    std::fs::write(&open, NON_MANIFOLD).unwrap();
    let sphere = dir.path().join("sphere.obj");
    write_obj(&sphere, &shapes::icosphere(1.0, 2)).unwrap();
    let out = dualloops_in(
        dir.path(),
        &["bench", open.to_str().unwrap(), sphere.to_str().unwrap()],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let table = String::from_utf8(out.stdout.clone()).unwrap();
    let rows: Vec<Vec<&str>> = table
        .lines()
        .skip(1)
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(rows.len(), 2, "{table}");
    assert_eq!(rows[0], ["open.obj", "error"], "{table}");
    assert_eq!(rows[1][0], "sphere.obj", "{table}");
    assert_eq!(rows[1].len(), 8, "{table}");
    assert!(stderr(&out).contains("non-manifold"), "{}", stderr(&out));
}

#[test]
fn a_time_limit_exits_1_naming_the_stage_and_leaves_good_files_alone() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = out_dir.to_str().unwrap();
    let good = dualloops(&["layout", "-o", out, "--no-optimize", "--quiet"]);
    assert_eq!(good.status.code(), Some(0), "{}", stderr(&good));
    let before: Vec<(PathBuf, Vec<u8>)> = files_in(&out_dir)
        .into_iter()
        .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
        .collect();
    assert!(!before.is_empty());
    let stopped = dualloops(&["layout", "-o", out, "--time-limit", "0.001", "--json"]);
    let err = stderr(&stopped);
    assert_eq!(stopped.status.code(), Some(1), "{err}");
    assert!(err.starts_with("error: the "), "{err}");
    assert!(
        err.contains(" stage stopped at the time limit of 0.001 s"),
        "{err}"
    );
    assert!(err.contains("no files were written"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(stopped.stdout.is_empty(), "no report on stdout");
    for (path, bytes) in &before {
        assert_eq!(&std::fs::read(path).unwrap(), bytes, "{}", path.display());
    }
    assert_eq!(files_in(&out_dir).len(), before.len());
    // Not a number of seconds: bad usage.
    for bad in ["-1", "0", "nan", "soon"] {
        let o = dualloops(&["layout", "--time-limit", bad]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "--time-limit {bad}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn an_edge_length_alone_asks_for_the_quad_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let o = dualloops(&[
        "layout",
        "-o",
        out_dir.to_str().unwrap(),
        "--no-optimize",
        "--edge-length",
        "0.1",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out_dir.join("quads.obj").is_file());
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("report.json")).unwrap()).unwrap();
    assert!(report["quad_mesh"]["faces"].as_u64().is_some_and(|n| n > 0));
}

/// `meshes` side by side in one OBJ file, each moved along x past the one before.
fn obj_of(meshes: &[dualloops::TriMesh]) -> String {
    let mut text = String::new();
    let mut x = 0.0;
    for m in meshes {
        let (lo, hi) = m.bounding_box();
        let shift = x - lo.x;
        for p in m.positions() {
            text.push_str(&format!("v {} {} {}\n", p.x + shift, p.y, p.z));
        }
        x += hi.x - lo.x + 1.0;
    }
    let mut base = 1;
    for m in meshes {
        for t in m.triangles() {
            text.push_str(&format!(
                "f {} {} {}\n",
                t[0] + base,
                t[1] + base,
                t[2] + base
            ));
        }
        base += m.n_vertices() as u32;
    }
    text
}

/// A file of two shapes: each gets its layout (a rounded box's six patches, a torus's
/// one), the files show both in the combined numbering, and the independent checker
/// finds the quad mesh's base complex to have their patches.
#[test]
fn a_file_of_two_shapes_gets_both_layouts() {
    use dualloops::DVec3;
    use dualloops::mesh::shapes;
    let shapes = [
        shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8),
        shapes::torus(1.0, 0.35, 32, 12),
    ];
    let (dir, path) = write_temp("two.obj", obj_of(&shapes).as_bytes());
    let out = dualloops_in(
        dir.path(),
        &[path.to_str().unwrap(), "--quad-mesh", "--json", "-o", "out"],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let patches = report["layout"]["patches"].as_u64().unwrap();
    assert_eq!(patches, 7, "{}", report["layout"]);
    assert_eq!(report["input"]["components"], 2);
    let components = report["components"].as_array().expect("a components array");
    let counts: Vec<(u64, u64, i64)> = components
        .iter()
        .map(|c| {
            (
                c["faces"].as_u64().unwrap(),
                c["patches"].as_u64().unwrap(),
                c["genus"].as_i64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        counts,
        [
            (shapes[0].n_faces() as u64, 6, 0),
            (shapes[1].n_faces() as u64, 1, 1)
        ]
    );
    assert!(components.iter().all(|c| c["valid"] == true));
    let read = |name: &str| std::fs::read(dir.path().join("out").join(name)).unwrap();
    let layout_obj = String::from_utf8(read("layout.obj")).unwrap();
    let groups = |obj: &str| -> Vec<String> {
        let mut g: Vec<String> = obj
            .lines()
            .filter_map(|l| l.strip_prefix("g "))
            .map(str::to_owned)
            .collect();
        g.dedup();
        g
    };
    let expected: Vec<String> = (0..patches).map(|p| format!("patch_{p}")).collect();
    assert_eq!(groups(&layout_obj), expected);
    let ids = ply_face_patches(&read("patches.ply"));
    assert!(ids.iter().all(|&p| p >= 0 && (p as u64) < patches));
    assert_eq!(ids.iter().max().map(|&p| p as u64), Some(patches - 1));
    let quads = String::from_utf8(read("quads.obj")).unwrap();
    let mut quad_groups = groups(&quads);
    quad_groups.sort_by_key(|g| g[6..].parse::<u64>().unwrap());
    assert_eq!(quad_groups, expected);
    let loops = String::from_utf8(read("loops.obj")).unwrap();
    assert_eq!(
        loops.lines().filter(|l| l.starts_with("o loop_")).count() as u64,
        report["loops"]["count"].as_u64().unwrap()
    );
    let Some(meshes) = meshes_dir() else {
        eprintln!("shared tools not found: the base complex is not checked");
        return;
    };
    let checker = meshes.join("../tools/base_complex.py");
    let theirs = Command::new("python3")
        .arg(&checker)
        .arg(dir.path().join("out/quads.obj"))
        .arg("--json")
        .output()
        .expect("python3 runs");
    assert!(theirs.status.success(), "{}", stderr(&theirs));
    let theirs: serde_json::Value = serde_json::from_slice(&theirs.stdout).unwrap();
    assert_eq!(theirs["patches"], patches, "{theirs}");
}

/// A shape beside a tetrahedron, too coarse for a layout: exit 1, one line naming the
/// component, and the files still written (the box's layout is fine).
#[test]
fn a_failing_component_is_named_in_the_message() {
    use dualloops::DVec3;
    use dualloops::mesh::shapes;
    let tet = dualloops::TriMesh::new(
        vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap();
    let shapes = [shapes::rounded_box(DVec3::new(1.0, 0.8, 0.6), 0.2, 8), tet];
    let (dir, path) = write_temp("two.obj", obj_of(&shapes).as_bytes());
    let out = dualloops_in(dir.path(), &[path.to_str().unwrap(), "-o", "out"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("component 2 of 2 (4 triangles)"), "{err}");
}

/// The boundary edges of an OBJ's faces (edges in one face only).
fn obj_boundary_edges(text: &str) -> usize {
    let mut count = std::collections::HashMap::new();
    for line in text.lines().filter(|l| l.starts_with("f ")) {
        let ids: Vec<u32> = line
            .split_whitespace()
            .skip(1)
            .map(|t| t.split('/').next().unwrap().parse().unwrap())
            .collect();
        for i in 0..ids.len() {
            let (a, b) = (ids[i], ids[(i + 1) % ids.len()]);
            *count.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
        }
    }
    count.values().filter(|&&c| c == 1).count()
}

/// An open surface is laid out (issue 28): a square plate is one patch with a node at
/// every corner, from one dual path per direction, and its quad mesh keeps the
/// boundary: the plate's four sides are the quad mesh's boundary, n quads a side.
#[test]
fn an_open_plate_is_one_patch_and_its_quad_mesh_keeps_the_boundary() {
    use dualloops::mesh::{io::write_obj, shapes};

    let dir = tempfile::tempdir().unwrap();
    let plate = dir.path().join("plate.obj");
    write_obj(&plate, &shapes::square_plate(1.0, 12)).unwrap();
    let out_dir = dir.path().join("out");
    let out = dualloops(&[
        "layout",
        plate.to_str().unwrap(),
        "-o",
        out_dir.to_str().unwrap(),
        "--quad-mesh",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(json["input"]["boundary_loops"], 1);
    let layout = &json["layout"];
    assert_eq!(layout["valid"], true, "{layout}");
    assert_eq!(layout["patches"], 1, "{layout}");
    assert_eq!(layout["nodes"], 4, "{layout}");
    assert_eq!(layout["euler_characteristic"], 1, "{layout}");
    assert_eq!(json["loops"]["count"], 2, "two dual paths");
    let loops = std::fs::read_to_string(out_dir.join("loops.obj")).unwrap();
    assert_eq!(loops.matches("dual path, boundary to boundary").count(), 2);
    let quads = std::fs::read_to_string(out_dir.join("quads.obj")).unwrap();
    let faces = quads.lines().filter(|l| l.starts_with("f ")).count();
    let side = (faces as f64).sqrt().round() as usize;
    assert_eq!(side * side, faces, "a square grid of quads");
    assert_eq!(
        obj_boundary_edges(&quads),
        4 * side,
        "the boundary, n edges a side"
    );
}
