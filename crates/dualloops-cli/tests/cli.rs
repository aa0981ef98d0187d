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
    assert_eq!(json["version"], 1);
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
        &["frobnicate", "--nope"],
        &["bench"],
    ] {
        let out = dualloops(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
    assert_eq!(dualloops(&["--help"]).status.code(), Some(0));
}

#[test]
fn layout_refuses_open_surfaces_and_says_what_is_not_built() {
    // An octahedron with one face missing has one boundary loop.
    let open: String = OCTAHEDRON
        .lines()
        .filter(|l| *l != "f 1 4 6")
        .map(|l| format!("{l}\n"))
        .collect();
    let (_dir, path) = write_temp("open.obj", open.as_bytes());
    let out = dualloops(&["layout", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("boundary loop"), "{}", stderr(&out));

    let (dir, path) = write_temp("closed.obj", OCTAHEDRON.as_bytes());
    let out = dualloops_in(
        dir.path(),
        &[path.to_str().unwrap(), "--features", "40", "--json"],
    );
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("not yet implemented"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // What is built ran: the report on stdout and in the default output folder.
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(json["params"]["feature_angle_deg"], 40.0);
    assert_eq!(json["params"]["alpha"], 30.0);
    assert_eq!(json["field"]["index_sum"], 2.0);
    // The loop stage ran; the primal stage is not built.
    assert!(json["loops"]["count"].is_u64());
    assert!(json["arrangement"]["regions"].is_u64());
    assert!(json["layout"].is_null());
    assert!(dir.path().join("dualloops-out/report.json").is_file());

    // No input: the demo surface, whose loops separate all its singularities.
    let dir = tempfile::tempdir().unwrap();
    let out = dualloops_in(dir.path(), &["--json"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("not yet implemented"));
    assert!(dir.path().join("dualloops-out/preview.png").is_file());
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let loops = json["loops"]["count"].as_u64().unwrap();
    assert!(loops > 0);
    assert_eq!(json["arrangement"]["all_regions_discs"], true);
    assert_eq!(json["arrangement"]["unseparated_singularity_pairs"], 0);
    // loops.obj holds one closed polyline per loop.
    let obj = std::fs::read_to_string(dir.path().join("dualloops-out/loops.obj")).unwrap();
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
    // --alpha takes effect: a different anisotropy gives different loops.
    let out = dualloops_in(dir.path(), &["--json", "--alpha", "3", "-o", "alpha3"]);
    let other: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(other["params"]["alpha"], 3.0);
    assert_ne!(other["loops"]["total_cost"], json["loops"]["total_cost"]);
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
fn bench_prints_a_row_per_mesh_and_says_what_is_missing() {
    let (dir, path) = write_temp("octahedron.obj", OCTAHEDRON.as_bytes());
    let p = path.to_str().unwrap();
    let out = dualloops_in(dir.path(), &["bench", p, p, "--json"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("not yet implemented"));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let rows = json.as_array().expect("an array of reports");
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["input"]["faces"], 8);
    assert_eq!(rows[0]["field"]["index_sum"], 2.0);
    // The loop stage runs in bench too, and its loop count is the table's.
    let loops = rows[0]["loops"]["count"].as_u64().expect("loops counted");
    let out = dualloops_in(dir.path(), &["bench", p]);
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(table.starts_with("name"), "{table}");
    let row: Vec<&str> = table.lines().nth(1).unwrap().split_whitespace().collect();
    assert_eq!(row[0], "octahedron.obj", "{table}");
    assert_eq!(row[3], loops.to_string(), "{table}");
}
