//! Part loading through the binary: the examples, real URDFs from pybullet_data checked
//! against trimesh, and the bad-input suite.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::common::{clampwise, have_external, root, stderr, stdout};

fn inspect_json(args: &[&str]) -> Value {
    let mut a = vec!["inspect", "--json"];
    a.extend_from_slice(args);
    let o = clampwise(&a, None);
    assert_eq!(
        o.status.code(),
        Some(0),
        "inspect {args:?} failed: {}",
        stderr(&o)
    );
    serde_json::from_str(&stdout(&o)).expect("inspect --json prints one JSON object")
}

fn body<'a>(v: &'a Value, name: &str) -> &'a Value {
    v["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["name"] == name)
        .unwrap_or_else(|| panic!("no body {name} in {v}"))
}

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().expect("an array of three numbers");
    [
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    ]
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

#[test]
fn inspect_json_has_the_documented_fields() {
    let v = inspect_json(&["examples/bracket/bracket.stl"]);
    for k in ["bodies", "warnings", "units", "tessellation"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let b = &v["bodies"][0];
    for k in [
        "name",
        "source",
        "geometry",
        "vertices",
        "faces",
        "volume",
        "center_of_mass",
        "bbox_min",
        "bbox_max",
        "characteristic_length",
        "watertight",
        "mass",
        "warnings",
    ] {
        assert!(b.get(k).is_some(), "missing bodies[0].{k}");
    }
    assert_eq!(v["units"], "m");
    assert_eq!(v["input_units"], "mm");
    assert_eq!(v["input_units_defaulted"], true);
}

#[test]
fn bracket_example_is_a_closed_part_in_millimetres() {
    let v = inspect_json(&["examples/bracket/bracket.stl"]);
    let b = &v["bodies"][0];
    assert_eq!(b["name"], "bracket");
    assert_eq!(b["geometry"], "mesh");
    assert_eq!(b["watertight"], true);
    assert_eq!(b["faces"], 268);
    // 80x50x10 base - 25x20x4 pocket - 15x50x4 step + 12x50x50 wall - 12x14x14 window (mm³)
    assert!((f(&b["volume"]) - 62648e-9).abs() < 1e-15);
    assert_eq!(vec3(&b["bbox_max"]), [0.08, 0.05, 0.06]);
    let com = vec3(&b["center_of_mass"]);
    assert!((com[1] - 0.025).abs() < 1e-12, "symmetric in y: {com:?}");
    // ℓ is the largest distance from the centre of mass to a vertex.
    let l = f(&b["characteristic_length"]);
    let corners = [
        [0.08, 0.0, 0.0],
        [0.08, 0.05, 0.0],
        [0.0, 0.0, 0.06],
        [0.0, 0.05, 0.06],
    ];
    let dmax = corners
        .iter()
        .map(|c| {
            ((c[0] - com[0]).powi(2) + (c[1] - com[1]).powi(2) + (c[2] - com[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    assert!((l - dmax).abs() < 1e-12, "{l} {dmax}");
}

#[test]
fn assembly_example_places_three_touching_bodies() {
    let v = inspect_json(&["examples/assembly/assembly.urdf"]);
    assert_eq!(v["bodies"].as_array().unwrap().len(), 3);
    let plate = body(&v, "base_plate");
    let block = body(&v, "block");
    let key = body(&v, "key");
    for b in [plate, block, key] {
        assert_eq!(b["geometry"], "collision");
        assert_eq!(b["watertight"], true);
    }
    // relative path and package:// both resolved
    assert!(plate["mesh_files"][0]
        .as_str()
        .unwrap()
        .ends_with("clampwise_examples/meshes/base_plate.stl"));
    assert!(block["mesh_files"][0]
        .as_str()
        .unwrap()
        .ends_with("clampwise_examples/meshes/block.stl"));
    // block turned by 90° about z: 30 x 50 footprint centred at (60, 40) mm
    let (lo, hi) = (vec3(&block["bbox_min"]), vec3(&block["bbox_max"]));
    let want_lo = [0.045, 0.015, 0.010];
    let want_hi = [0.075, 0.065, 0.035];
    for k in 0..3 {
        assert!((lo[k] - want_lo[k]).abs() < 1e-12, "{lo:?}");
        assert!((hi[k] - want_hi[k]).abs() < 1e-12, "{hi:?}");
    }
    // seated: the block's bottom on the pocket floor (z = 10 mm), 5 mm below the plate top;
    // the key's bottom on the keyseat floor, 8 mm below the block top
    assert!((f(&plate["bbox_max"][2]) - 0.015).abs() < 1e-12);
    assert!((f(&block["bbox_min"][2]) - 0.010).abs() < 1e-12);
    assert!((f(&block["bbox_max"][2]) - f(&key["bbox_min"][2]) - 0.008).abs() < 1e-12);
    // the pocket: plate volume 120 x 80 x 15 less 30 x 50 x 5 (mm³)
    let want = (120.0 * 80.0 * 15.0 - 30.0 * 50.0 * 5.0) * 1e-9;
    assert!((f(&plate["volume"]) - want).abs() < 1e-12 * want);
    // inertial mass and centre of mass of the block (aluminium, block less its keyseat:
    // 37.5 cm³ − 2.048 cm³)
    assert!((f(&block["mass"]) - 0.095720).abs() < 1e-6);
    assert_eq!(block["center_of_mass_source"], "inertial");
    assert!(
        block["warnings"].as_array().unwrap().is_empty(),
        "{}",
        block["warnings"]
    );
    // the key is a box primitive: 16 x 16 x 20 mm, centred over (60, 50) mm
    let want = 0.016 * 0.016 * 0.020;
    assert!((f(&key["volume"]) - want).abs() < 1e-12 * want);
    assert_eq!(v["tessellation"]["segments"], 32);
    let com = vec3(&key["center_of_mass"]);
    assert!((com[0] - 0.060).abs() < 1e-12 && (com[1] - 0.050).abs() < 1e-12);
    assert!((com[2] - 0.037).abs() < 1e-12);
}

#[test]
fn profile_examples_agree() {
    let d = inspect_json(&["examples/profile/profile.dxf"]);
    let j = inspect_json(&["examples/profile/profile.json"]);
    assert_eq!(d["profile"], j["profile"]);
    assert_eq!(d["profile"]["vertices"].as_array().unwrap().len(), 11);
    assert!((f(&d["profile"]["area"]) - 4310e-6).abs() < 1e-12);
    assert_eq!(d["profile"]["convex"], false);
}

#[test]
fn inspect_output_is_reproducible() {
    let a = clampwise(
        &["inspect", "--json", "examples/assembly/assembly.urdf"],
        None,
    );
    let b = clampwise(
        &["inspect", "--json", "examples/assembly/assembly.urdf"],
        None,
    );
    assert_eq!(a.stdout, b.stdout);
    let h = clampwise(&["inspect", "examples/assembly/assembly.urdf"], None);
    assert_eq!(h.status.code(), Some(0));
    assert!(stdout(&h).contains("base_plate"));
}

#[test]
fn units_option_scales_bare_meshes() {
    let mm = inspect_json(&["examples/bracket/bracket.stl"]);
    let inch = inspect_json(&["examples/bracket/bracket.stl", "--units", "in"]);
    let r = f(&inch["bodies"][0]["volume"]) / f(&mm["bodies"][0]["volume"]);
    assert!((r - 25.4f64.powi(3)).abs() < 1e-6 * r);
    assert_eq!(inch["input_units_defaulted"], false);
    // URDF is metres by specification
    let o = clampwise(
        &[
            "inspect",
            "examples/assembly/assembly.urdf",
            "--units",
            "mm",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
}

fn write(dir: &Path, rel: &str, text: &str) -> PathBuf {
    let p = dir.join(rel);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, text).unwrap();
    p
}

const PKG_URDF: &str = r#"<robot name="r"><link name="l"><collision><geometry>
<mesh filename="package://my_parts/meshes/block.stl" scale="0.001 0.001 0.001"/>
</geometry></collision></link></robot>"#;

#[test]
fn package_path_flag_and_ros_package_path_resolve_packages() {
    let t = tempfile::tempdir().unwrap();
    let urdf = write(t.path(), "robot/r.urdf", PKG_URDF);
    let pkg = t.path().join("elsewhere/my_parts");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::copy(
        root().join("examples/assembly/clampwise_examples/meshes/block.stl"),
        pkg.join("meshes/block.stl"),
    )
    .unwrap();
    let u = urdf.to_str().unwrap();
    let bin = env!("CARGO_BIN_EXE_clampwise");
    let run = |args: &[&str], ros: Option<&Path>| {
        let mut c = Command::new(bin);
        c.args(args)
            .env_remove("ROS_PACKAGE_PATH")
            .env_remove("AMENT_PREFIX_PATH");
        if let Some(r) = ros {
            c.env("ROS_PACKAGE_PATH", r);
        }
        c.output().unwrap()
    };
    let o = run(&["inspect", "--json", u], None);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("my_parts") && e.contains("--package-path"),
        "{e}"
    );
    assert!(e.contains("link \"l\""), "{e}");
    let flag = format!("my_parts={}", pkg.display());
    let o = run(&["inspect", "--json", u, "--package-path", &flag], None);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    // the example block: 50 x 30 x 25 mm less its 16 x 16 x 8 mm keyseat
    assert!((f(&v["bodies"][0]["volume"]) - 35452e-9).abs() < 1e-15);
    let o = run(&["inspect", "--json", u], Some(&t.path().join("elsewhere")));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

// ------------------------------------------------------------------ real URDFs

const PYB: &str = "tests/data/pybullet";

fn trimesh_available() -> bool {
    Command::new("python3")
        .args(["-c", "import trimesh"])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Runs the independent trimesh computation on `part`.
fn trimesh_props(part: &str, scale: Option<f64>) -> Value {
    let mut c = Command::new("python3");
    c.arg(root().join(PYB).join("trimesh_check.py"))
        .arg(root().join(part));
    if let Some(s) = scale {
        c.arg(s.to_string());
    }
    let o = c.output().expect("run python3");
    assert!(o.status.success(), "trimesh_check failed: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

/// Compares every watertight body of `part` against trimesh; returns how many were compared.
fn compare_with_trimesh(part: &str, extra: &[&str], scale: Option<f64>) -> usize {
    let mut args = vec![part, "--allow-open"];
    args.extend_from_slice(extra);
    let ours = inspect_json(&args);
    let theirs = trimesh_props(part, scale);
    let mut compared = 0;
    for b in ours["bodies"].as_array().unwrap() {
        let name = b["name"].as_str().unwrap();
        let t = &theirs["bodies"][name];
        assert!(!t.is_null(), "trimesh has no body {name}");
        if b["watertight"] != true || t.get("skipped").is_some() {
            continue;
        }
        let (v, tv) = (f(&b["volume"]), f(&t["volume"]));
        assert!(
            (v - tv).abs() <= 1e-6 * tv.abs(),
            "{part} {name}: volume {v} vs trimesh {tv}"
        );
        let (c, tc) = (vec3(&b["mesh_center_of_mass"]), vec3(&t["center_of_mass"]));
        let l = f(&b["characteristic_length"]);
        let d = ((c[0] - tc[0]).powi(2) + (c[1] - tc[1]).powi(2) + (c[2] - tc[2]).powi(2)).sqrt();
        assert!(
            d <= 1e-6 * l,
            "{part} {name}: centre of mass {c:?} vs trimesh {tc:?} (ℓ = {l})"
        );
        compared += 1;
    }
    compared
}

#[test]
fn volumes_and_centres_agree_with_trimesh() {
    if !have_external("python3 with trimesh", trimesh_available()) {
        return;
    }
    for i in 100..=104 {
        let p = format!("{PYB}/random_urdfs/{i}/{i}.urdf");
        assert_eq!(compare_with_trimesh(&p, &[], None), 1, "{p}");
    }
    // panda: every link but link6 (an open shell) is closed once its vertices are welded.
    assert_eq!(
        compare_with_trimesh(&format!("{PYB}/franka_panda/panda.urdf"), &[], None),
        10
    );
    assert_eq!(
        compare_with_trimesh(
            &format!("{PYB}/kuka_iiwa/meshes/finger_base_left.stl"),
            &["--units", "m"],
            None
        ),
        1
    );
    assert_eq!(
        compare_with_trimesh("examples/assembly/assembly.urdf", &[], None),
        3
    );
    assert_eq!(
        compare_with_trimesh("examples/bracket/bracket.stl", &[], Some(0.001)),
        1
    );
}

#[test]
fn kuka_iiwa_loads_every_link_with_open_meshes_flagged() {
    let p = format!("{PYB}/kuka_iiwa/model.urdf");
    let o = clampwise(&["inspect", &p], None);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("model.urdf") && e.contains("lbr_iiwa_link_0") && e.contains("--allow-open"),
        "{e}"
    );
    let v = inspect_json(&[&p, "--allow-open"]);
    let bodies = v["bodies"].as_array().unwrap();
    assert_eq!(bodies.len(), 8);
    for (i, b) in bodies.iter().enumerate() {
        assert_eq!(b["name"], format!("lbr_iiwa_link_{i}"));
        assert_eq!(b["geometry"], "collision");
        assert_eq!(b["watertight"], false);
        assert!(b["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("not watertight")));
        assert!(f(&b["volume"]) > 0.0);
    }
    // link_0 has mass 0 in its inertial block: the mesh gives its centre of mass.
    assert_eq!(bodies[0]["center_of_mass_source"], "mesh");
    assert_eq!(f(&bodies[1]["mass"]), 4.0);
    // the arm is stacked along z at zero joint angles: link 1 starts at the 0.1575 m joint
    assert!((f(&bodies[1]["pose"]["xyz"][2]) - 0.1575).abs() < 1e-12);
    let warnings = v["warnings"].as_array().unwrap();
    assert_eq!(
        warnings
            .iter()
            .filter(|w| w.as_str().unwrap().contains("taken at position 0"))
            .count(),
        7
    );
}

#[test]
fn franka_panda_resolves_package_meshes_and_skips_empty_links() {
    let v = inspect_json(&[&format!("{PYB}/franka_panda/panda.urdf"), "--allow-open"]);
    let bodies = v["bodies"].as_array().unwrap();
    assert_eq!(bodies.len(), 11);
    let w: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(w
        .iter()
        .any(|w| w.contains("\"panda_link8\" has no geometry")));
    assert!(w
        .iter()
        .any(|w| w.contains("\"panda_grasptarget\" has no geometry")));
    assert!(w
        .iter()
        .any(|w| w.contains("\"panda_finger_joint1\" is prismatic")));
    assert_eq!(body(&v, "panda_link6")["watertight"], false);
    assert_eq!(body(&v, "panda_link0")["watertight"], true);
    // the right finger is the left one turned by π about z (its visual origin rpy)
    let (l, r) = (body(&v, "panda_leftfinger"), body(&v, "panda_rightfinger"));
    assert!((f(&l["volume"]) - f(&r["volume"])).abs() < 1e-12 * f(&l["volume"]));
    // package://meshes/... found by walking up to franka_panda/meshes
    assert!(l["mesh_files"][0]
        .as_str()
        .unwrap()
        .ends_with("franka_panda/meshes/collision/finger.obj"));
}

// ------------------------------------------------------------------ bad input

fn assert_bad(args: &[&str], must_contain: &[&str]) {
    let o = clampwise(args, None);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert!(!e.contains("panicked"), "{args:?} panicked: {e}");
    for m in must_contain {
        assert!(e.contains(m), "{args:?}: stderr lacks {m:?}: {e}");
    }
}

#[test]
fn malformed_urdf_names_the_line() {
    assert_bad(
        &["inspect", "tests/data/bad/malformed.urdf"],
        &["malformed.urdf", "line 6", "malformed URDF", "</link>"],
    );
}

#[test]
fn missing_mesh_names_the_link_and_file() {
    assert_bad(
        &["inspect", "tests/data/bad/missing_mesh.urdf"],
        &[
            "missing_mesh.urdf",
            "link \"arm\"",
            "does_not_exist.stl",
            "not found",
        ],
    );
}

#[test]
fn unresolvable_package_names_the_link_uri_and_places_searched() {
    assert_bad(
        &["inspect", "tests/data/bad/bad_package.urdf"],
        &[
            "bad_package.urdf",
            "link \"gripper\"",
            "package://no_such_package_xyz/meshes/a.stl",
            "ROS_PACKAGE_PATH",
            "AMENT_PREFIX_PATH",
            "--package-path no_such_package_xyz=DIR",
        ],
    );
}

#[test]
fn binary_stl_with_nan_names_the_triangle() {
    assert_bad(
        &["inspect", "tests/data/bad/nan_binary.stl"],
        &[
            "nan_binary.stl",
            "triangle 3, vertex 1",
            "not a finite number",
        ],
    );
}

#[test]
fn ascii_stl_with_nan_names_the_line() {
    assert_bad(
        &["inspect", "tests/data/bad/nan_ascii.stl"],
        &["nan_ascii.stl", "line 26", "not a finite number"],
    );
}

#[test]
fn non_watertight_mesh_is_rejected_unless_allowed() {
    assert_bad(
        &["inspect", "tests/data/bad/open.stl"],
        &["open.stl", "not watertight", "--allow-open"],
    );
    let v = inspect_json(&["tests/data/bad/open.stl", "--allow-open"]);
    assert_eq!(v["bodies"][0]["watertight"], false);
}

#[test]
fn self_intersecting_polygons_name_the_edges() {
    assert_bad(
        &["inspect", "tests/data/bad/bowtie.json"],
        &["bowtie.json", "vertices", "edges 0", "intersect"],
    );
    assert_bad(
        &["inspect", "tests/data/bad/bowtie.dxf"],
        &["bowtie.dxf", "LWPOLYLINE at line", "intersect"],
    );
}

#[test]
fn other_bad_part_inputs_fail_cleanly() {
    let t = tempfile::tempdir().unwrap();
    let cases = [
        ("empty.stl", ""),
        ("junk.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n"),
        ("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n"),
        ("nan.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n"),
        ("noroot.urdf", "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/></robot>"),
        ("neg.urdf", "<robot name=\"r\"><link name=\"a\"><collision><geometry><box size=\"1 -1 1\"/></geometry></collision></link></robot>"),
        ("p.json", "{\"format\":\"clampwise.polygon/2\",\"vertices\":[]}"),
        ("p2.json", "{\"format\":\"clampwise.polygon/1\",\"vertices\":[[0,0],[1,1]]}"),
        ("x.dxf", "0\nSECTION\n2\nENTITIES\n0\nLINE\n10\n0\n20\n0\n0\nENDSEC\n0\nEOF\n"),
        ("part.step", "ISO-10303-21;"),
    ];
    for (name, text) in cases {
        let p = write(t.path(), name, text);
        let o = clampwise(&["inspect", p.to_str().unwrap()], None);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(!e.contains("panicked"), "{name}: {e}");
        assert!(e.contains(name), "{name}: the message names the file: {e}");
    }
}
