//! Hostile input (issue 18): one regression test per class of the adversarial run — wrong
//! exit code, vague message, NaN in an output, crash, hang, out of memory, panic, and
//! `validate` disagreeing with the commands. Each case exits 0, 1 or 2 as the contract
//! says, within 2 s, and prints no NaN. The inputs are the literal failing cases.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::common::root;

/// What one run gave.
struct Ran {
    code: i32,
    out: String,
    err: String,
}

/// Runs `clampwise` with `args` in `dir`; its exit code (−1 when killed), stdout, stderr,
/// the CPU time it used (user + system, from `wait4`) and the wall time.
// The child is reaped by `libc::wait4` (which also gives its rusage), not `Child::wait`.
#[allow(clippy::zombie_processes)]
fn run_timed(args: &[&str], dir: &Path) -> (i32, String, String, Duration, Duration) {
    use std::io::Read;
    use std::process::{Command, Stdio};
    let t = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_clampwise"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run clampwise");
    let mut so = child.stdout.take().expect("stdout");
    let mut se = child.stderr.take().expect("stderr");
    let out = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = so.read_to_end(&mut v);
        v
    });
    let err = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = se.read_to_end(&mut v);
        v
    });
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: an all-zero rusage is valid; wait4 reaps our own child and fills both.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let got = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(got, pid, "wait4 failed");
    let wall = t.elapsed();
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    let cpu = tv(usage.ru_utime) + tv(usage.ru_stime);
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -1
    };
    let text = |v: Vec<u8>| String::from_utf8_lossy(&v).into_owned();
    (
        code,
        text(out.join().expect("stdout reader")),
        text(err.join().expect("stderr reader")),
        cpu,
        wall,
    )
}

/// Runs `clampwise args` in `dir` and checks the contract every hostile case keeps: it
/// ends within 2 s — of wall time, or of CPU time when a machine busy with the rest of the
/// suite stretches the wall time (a hang exceeds both) — is not killed by a signal, and
/// prints no NaN or infinity.
fn run(args: &[&str], dir: &Path) -> Ran {
    let (code, out, err, cpu, wall) = run_timed(args, dir);
    let r = Ran { code, out, err };
    assert!(
        wall < Duration::from_secs(2) || cpu < Duration::from_secs(2),
        "clampwise {args:?} took {cpu:?} of CPU, {wall:?} of wall time\n{}",
        r.err
    );
    assert!(r.code >= 0, "clampwise {args:?} was killed: {}", r.err);
    assert!(
        !r.err.contains("panicked") && !r.err.contains("overflowed its stack"),
        "clampwise {args:?} crashed: {}",
        r.err
    );
    let lower = r.out.to_lowercase();
    assert!(
        !lower.contains("nan") && !lower.contains("inf,") && !lower.contains("infinity"),
        "clampwise {args:?} printed a non-finite number:\n{}",
        r.out
    );
    r
}

/// Runs and checks the exit code; for code 2 also that the message names `needle`.
fn expect(args: &[&str], dir: &Path, code: i32, needle: &str) -> Ran {
    let r = run(args, dir);
    assert_eq!(
        r.code, code,
        "clampwise {args:?}: exit {} (expected {code})\nstdout: {}\nstderr: {}",
        r.code, r.out, r.err
    );
    let all = format!("{}{}", r.out, r.err);
    assert!(
        all.contains(needle),
        "clampwise {args:?}: the output does not name {needle:?}:\n{all}"
    );
    r
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write input");
    p
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// The examples' planar triangle grasp with one contact moved to `point`.
fn triangle_grasp(point: &str, extra: &str) -> String {
    format!(
        r#"{{"format": "clampwise.grasp/1", "space": "planar", "contacts": [
  {{"point": {point}, "normal": [0.0, 1.0], "model": "coulomb", "mu": 0.2}},
  {{"point": [0.8660254037844386, 0.5], "normal": [-0.8660254037844386, -0.5], "model": "coulomb", "mu": 0.2}},
  {{"point": [-0.8660254037844386, 0.5], "normal": [0.8660254037844386, -0.5], "model": "coulomb", "mu": 0.2}}
 ]{extra}}}"#
    )
}

/// `validate` and every grasp command agree: exit 2, naming `field`.
fn grasp_refused_everywhere(text: &str, field: &str) {
    let d = tmp();
    write(d.path(), "g.json", text);
    expect(&["validate", "g.json"], d.path(), 2, field);
    expect(&["closure", "g.json"], d.path(), 2, field);
    expect(&["measure", "g.json"], d.path(), 2, field);
    expect(
        &["forces", "g.json", "--wrench", "0,1,0"],
        d.path(),
        2,
        field,
    );
}

// --- wrong exit code -------------------------------------------------------------------

#[test]
fn grasp_point_at_1e20_is_bad_input_for_validate_and_commands() {
    grasp_refused_everywhere(&triangle_grasp("[1e20, 0.0]", ""), "contacts[0].point[0]");
}

#[test]
fn forces_wrench_of_1e308_is_bad_input() {
    let g = root().join("examples/grasps/triangle.json");
    let g = g.to_str().unwrap();
    let d = tmp();
    expect(
        &["forces", g, "--wrench", "0,1e308,0"],
        d.path(),
        2,
        "--wrench",
    );
    // Large but within the bound: an answer (outside the resistible set), not a failure.
    expect(&["forces", g, "--wrench", "0,1e9,0"], d.path(), 1, "");
}

const TWO_BOXES_NAN: &str = r#"<?xml version="1.0"?>
<robot name="s">
  <link name="a"><collision><geometry><box size="0.05 0.03 0.02"/></geometry></collision></link>
  <link name="b"><collision><geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>
  <joint name="j" type="fixed"><parent link="a"/><child link="b"/>
    <origin xyz="NaN 0 0.02" rpy="0 0 0"/></joint>
</robot>
"#;

#[test]
fn urdf_nan_joint_origin_is_bad_input_naming_the_joint() {
    let d = tmp();
    write(d.path(), "nan.urdf", TWO_BOXES_NAN);
    expect(
        &["inspect", "nan.urdf"],
        d.path(),
        2,
        "joint \"j\" <origin>",
    );
    expect(
        &["inspect", "nan.urdf", "--json"],
        d.path(),
        2,
        "not finite",
    );
}

// --- vague message ---------------------------------------------------------------------

#[test]
fn tiny_characteristic_length_names_the_field_in_validate_and_commands() {
    grasp_refused_everywhere(
        &triangle_grasp("[0.0, -1.0]", r#", "characteristic_length": 5e-324"#),
        "characteristic_length",
    );
}

/// A job for the bracket example with `extra` TOML appended (table sections last).
fn bracket_job(dir: &Path, extra: &str) {
    std::fs::copy(
        root().join("examples/bracket/bracket.stl"),
        dir.join("bracket.stl"),
    )
    .expect("copy part");
    write(
        dir,
        "job.toml",
        &format!(
            "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[[parts]]\nid = \"bracket\"\nsource = \"bracket.stl\"\n{extra}"
        ),
    );
}

#[test]
fn huge_load_force_names_the_field_in_validate_and_plan() {
    let d = tmp();
    bracket_job(
        d.path(),
        "\n[[mechanics.loads]]\nname = \"cut\"\nforce = [0.0, 1e308, 0.0]\n",
    );
    let field = "mechanics.loads[0].force[1]";
    expect(&["validate", "job.toml"], d.path(), 2, field);
    let r = expect(&["plan", "job.toml", "-o", "out"], d.path(), 2, field);
    assert!(r.err.contains("job.toml"), "{}", r.err);
    assert!(
        !d.path().join("out/layout.json").exists(),
        "nothing written"
    );
}

// --- NaN / inf in an output ------------------------------------------------------------

#[test]
fn reactive_huge_beam_spacing_and_offset_are_refused_not_nan() {
    let p = root().join("examples/profile/profile.dxf");
    let p = p.to_str().unwrap();
    let d = tmp();
    expect(
        &["reactive", p, "--beam-spacing", "1e308", "--json"],
        d.path(),
        2,
        "--beam-spacing",
    );
    expect(
        &["reactive", p, "--offset", "1e308,0", "--json"],
        d.path(),
        2,
        "--offset",
    );
    expect(
        &["reactive", p, "--theta0", "1e308"],
        d.path(),
        2,
        "--theta0",
    );
}

#[test]
fn polygon_vertex_at_1e308_is_refused_by_validate_and_grasp3() {
    let d = tmp();
    write(
        d.path(),
        "p.json",
        r#"{"format": "clampwise.polygon/1", "units": "mm",
            "vertices": [[0, 0], [1e308, 0], [60, 40], [0, 40]]}"#,
    );
    expect(&["validate", "p.json"], d.path(), 2, "vertices[1][0]");
    expect(&["grasp3", "p.json", "--json"], d.path(), 2, "vertex 1");
}

#[test]
fn huge_kit_shapes_are_refused_by_validate() {
    let kit = std::fs::read_to_string(root().join("fixtures-lib/system16-metric.toml"))
        .expect("kit in fixtures-lib");
    let Some(at) = kit.find("radius = ") else {
        panic!("the kit has a radius to break");
    };
    let at = at + "radius = ".len();
    let end = at + kit[at..].find([',', ' ', '}']).unwrap();
    let bad = format!("{}1e308{}", &kit[..at], &kit[end..]);
    let d = tmp();
    write(d.path(), "kit.toml", &bad);
    expect(&["validate", "kit.toml"], d.path(), 2, "radius");
}

// --- crash (abort, stack overflow) -----------------------------------------------------

#[test]
fn ngc_with_10000_nested_brackets_or_a_long_line_is_refused() {
    let d = tmp();
    let part = root().join("examples/profile/profile.json");
    let part = part.to_str().unwrap();
    write(
        d.path(),
        "deep.ngc",
        &format!("#1 = {}1{}\nM2\n", "[".repeat(10_000), "]".repeat(10_000)),
    );
    expect(
        &["simulate", "deep.ngc", "--part", part],
        d.path(),
        2,
        "255",
    );
    // Within the line limit, the nesting limit holds.
    write(
        d.path(),
        "nested.ngc",
        &format!("#1 = {}1{}\nM2\n", "[".repeat(100), "]".repeat(100)),
    );
    expect(
        &["simulate", "nested.ngc", "--part", part],
        d.path(),
        2,
        "nested deeper than 64",
    );
    write(
        d.path(),
        "signs.ngc",
        &format!("#1 = [{}1]\nM2\n", "-".repeat(200)),
    );
    expect(
        &["simulate", "signs.ngc", "--part", part],
        d.path(),
        2,
        "nested deeper than 64",
    );
    write(
        d.path(),
        "long.ngc",
        &format!("G0 X1{}\nM2\n", " ".repeat(100_000)),
    );
    expect(
        &["simulate", "long.ngc", "--part", part],
        d.path(),
        2,
        "line 1",
    );
}

#[test]
fn urdf_nested_thousands_deep_is_refused_and_a_long_chain_loads() {
    let d = tmp();
    let deep = format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"d\">{}{}</robot>\n",
        "<link name=\"x\">".repeat(5000),
        "</link>".repeat(5000)
    );
    write(d.path(), "deep.urdf", &deep);
    expect(&["inspect", "deep.urdf"], d.path(), 2, "deeper than 64");
    // A kinematic chain of 1000 links is flat XML: it loads (iteratively).
    let n = 1000;
    let mut chain = String::from("<?xml version=\"1.0\"?>\n<robot name=\"c\">\n");
    for i in 0..n {
        chain.push_str(&format!("<link name=\"l{i}\"><collision><geometry><box size=\"0.01 0.01 0.01\"/></geometry></collision></link>\n"));
    }
    for i in 1..n {
        chain.push_str(&format!("<joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.01\"/></joint>\n", i - 1));
    }
    chain.push_str("</robot>\n");
    write(d.path(), "chain.urdf", &chain);
    expect(&["inspect", "chain.urdf", "--json"], d.path(), 0, "l999");
}

#[test]
fn huge_counts_in_a_job_are_refused_before_allocating() {
    let d = tmp();
    bracket_job(
        d.path(),
        "\n[mechanics]\ncone_points = 1000000\n\n[placement]\ntranslation_samples = 9223372036854775807\nrotation_step = 0.0001\n\n[table]\nextent = [4000000000, 1]\n",
    );
    for field in [
        "mechanics.cone_points",
        "placement.translation_samples",
        "placement.rotation_step",
        "table.extent[0]",
    ] {
        expect(&["validate", "job.toml"], d.path(), 2, field);
    }
    expect(
        &["plan", "job.toml", "-o", "out"],
        d.path(),
        2,
        "mechanics.cone_points",
    );
}

/// Runs `validate FILE` in `dir` and checks it lists every one of `places`, each once, in
/// the shape `FILE: PLACE: what is wrong (hint: …)`, with exit 2 and the count.
fn validate_lists_all(dir: &Path, file: &str, places: &[&str]) {
    let r = run(&["validate", file], dir);
    assert_eq!(r.code, 2, "validate {file}: {}{}", r.out, r.err);
    let all = format!("{}{}", r.out, r.err);
    for place in places {
        let head = format!("{file}: {place}: ");
        let lines: Vec<&str> = r.out.lines().filter(|l| l.starts_with(&head)).collect();
        assert_eq!(
            lines.len(),
            1,
            "validate {file}: {place} listed once:\n{all}"
        );
        assert!(
            lines[0].ends_with("(hint: the bounds and their reasons are in formats/limits.md)"),
            "validate {file}: {place} without the hint: {}",
            lines[0]
        );
    }
    assert!(
        all.contains(&format!("{file}: {} problems found", places.len())),
        "validate {file}: not {} problems:\n{all}",
        places.len()
    );
}

#[test]
fn validate_lists_every_out_of_bound_field_of_a_job_a_kit_and_a_grasp_at_once() {
    let d = tmp();
    bracket_job(
        d.path(),
        "\n[mechanics]\ncone_points = 9223372036854775808\nmu = 1e308\ndensity = 1e300\n\n\
         [[mechanics.loads]]\nname = \"cut\"\nforce = [0.0, 1e308, 0.0]\ntorque = [1e300, 0.0, 0.0]\n\n\
         [placement]\ntranslation_samples = 9223372036854775807\nrotation_step = 0.0001\n\n\
         [table]\nextent = [4000000000, 1]\n",
    );
    let job_places = [
        "mechanics.cone_points",
        "mechanics.mu",
        "mechanics.density",
        "mechanics.loads[0].force[1]",
        "mechanics.loads[0].torque[0]",
        "placement.translation_samples",
        "placement.rotation_step",
        "table.extent[0]",
    ];
    validate_lists_all(d.path(), "job.toml", &job_places);
    // plan refuses the same job with the same list, before any work.
    let r = expect(
        &["plan", "job.toml", "-o", "out"],
        d.path(),
        2,
        "8 problems found",
    );
    for place in job_places {
        assert!(
            r.err.contains(&format!("job.toml: {place}: ")),
            "{place}: {}",
            r.err
        );
    }

    let kit = std::fs::read_to_string(root().join("fixtures-lib/system16-metric.toml"))
        .expect("kit in fixtures-lib");
    let bad = kit
        .replacen("pitch = 50.0", "pitch = 1e308", 1)
        .replacen("extent = [20, 20]", "extent = [4000000000, 20]", 1)
        .replacen(
            "radius = 8.0, height = 20.0",
            "radius = 1e308, height = 20.0",
            1,
        )
        .replacen("max_force = 5000.0", "max_force = 1e300", 1);
    assert_ne!(bad, kit);
    write(d.path(), "kit.toml", &bad);
    validate_lists_all(
        d.path(),
        "kit.toml",
        &[
            "table.pitch",
            "table.extent[0]",
            "elements[0].shapes[0].radius",
            "elements[0].max_force",
        ],
    );

    let grasp = triangle_grasp(
        "[1e20, 0.0]",
        r#", "cone_points": 9223372036854775808, "characteristic_length": 5e-324"#,
    )
    .replacen("\"mu\": 0.2", "\"mu\": 1e308", 1);
    write(d.path(), "g.json", &grasp);
    validate_lists_all(
        d.path(),
        "g.json",
        &[
            "contacts[0].point[0]",
            "contacts[0].mu",
            "characteristic_length",
            "cone_points",
        ],
    );
}

#[test]
fn translation_samples_of_i64_max_or_cone_points_of_2_pow_63_in_a_job_stop_plan_at_once() {
    let d = tmp();
    bracket_job(
        d.path(),
        "\n[placement]\ntranslation_samples = 9223372036854775807\n",
    );
    expect(
        &["plan", "job.toml", "-o", "out"],
        d.path(),
        2,
        "placement.translation_samples: is 9223372036854775807; at most 32",
    );
    bracket_job(
        d.path(),
        "\n[mechanics]\ncone_points = 9223372036854775808\n",
    );
    expect(
        &["plan", "job.toml", "-o", "out"],
        d.path(),
        2,
        "mechanics.cone_points",
    );
    assert!(!d.path().join("out").exists(), "nothing written");
}

#[test]
fn cone_points_of_2_pow_63_in_a_grasp_is_bad_input() {
    grasp_refused_everywhere(
        &triangle_grasp("[0.0, -1.0]", r#", "cone_points": 9223372036854775808"#),
        "cone_points",
    );
}

// --- hang ------------------------------------------------------------------------------

#[test]
fn reactive_on_a_sphere_or_capsule_urdf_or_a_circle_dxf_ends_quickly() {
    let d = tmp();
    write(
        d.path(),
        "sphere.urdf",
        r#"<robot name="s"><link name="a"><collision><geometry><sphere radius="0.02"/></geometry></collision></link></robot>"#,
    );
    write(
        d.path(),
        "capsule.urdf",
        r#"<robot name="c"><link name="a"><collision><geometry><capsule radius="0.01" length="0.03"/></geometry></collision></link></robot>"#,
    );
    // A circle of radius 20 mm: one closed LWPOLYLINE of two half-circle arcs (bulge 1).
    write(
        d.path(),
        "circle.dxf",
        "0\nSECTION\n2\nHEADER\n9\n$INSUNITS\n70\n4\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n0\nLWPOLYLINE\n8\n0\n90\n2\n70\n1\n10\n-20\n20\n0\n42\n1\n10\n20\n20\n0\n42\n1\n0\nENDSEC\n0\nEOF\n",
    );
    // With the default beams: refused before the run (the width varies less than D12,
    // so there is no valley to find). With beams fine enough to see the tessellation's
    // facets: a run that ends (stopped in a facet's valley, or round after a full turn).
    for part in ["sphere.urdf", "capsule.urdf", "circle.dxf"] {
        let r = expect(&["reactive", part, "--json"], d.path(), 1, "\"refused\"");
        assert!(r.out.contains("cannot grasp"), "{part}: {}", r.out);
        let r = run(
            &["reactive", part, "--json", "--beam-spacing", "0.01"],
            d.path(),
        );
        assert!(
            r.code == 0 || r.code == 1,
            "{part}: exit {}: {}",
            r.code,
            r.err
        );
        assert!(r.out.contains("\"ending\""), "{part}: {}", r.out);
    }
}

#[test]
fn tiny_beam_spacings_are_refused() {
    let p = root().join("examples/profile/profile.dxf");
    let p = p.to_str().unwrap();
    let d = tmp();
    expect(
        &["reactive", p, "--beam-spacing", "1e-320"],
        d.path(),
        2,
        "--beam-spacing",
    );
    write(d.path(), "p.ngc", "G0 X0 Y0\nM2\n");
    expect(
        &["simulate", "p.ngc", "--part", p, "--beam-spacing", "1e-320"],
        d.path(),
        2,
        "--beam-spacing",
    );
    // A job in metres with a 50 (m) beam spacing.
    bracket_job(
        d.path(),
        "\n[mechanics]\nunits = \"m\"\n\n[gripper]\nbeam_spacing = 50.0\n",
    );
    expect(
        &["validate", "job.toml"],
        d.path(),
        2,
        "gripper.beam_spacing",
    );
}

#[test]
fn grasp2_huge_cone_points_or_mu_are_refused() {
    let d = tmp();
    let part = root().join("examples/bracket/bracket.stl");
    let part = part.to_str().unwrap();
    expect(
        &["grasp2", part, "--mu", "0.5", "--cone-points", "1000000"],
        d.path(),
        2,
        "--cone-points",
    );
    expect(&["grasp2", part, "--mu", "1e308"], d.path(), 2, "--mu");
}

/// A simple polygon of `n` vertices near a circle of radius 60 mm; every other vertex is
/// `zig` mm further out (a dense zigzag when `zig` is large).
fn ring(n: usize, zig: f64) -> String {
    let vs: Vec<String> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let r = if i % 2 == 0 { 60.0 + zig } else { 60.0 };
            format!("[{:.6}, {:.6}]", r * a.cos(), r * a.sin())
        })
        .collect();
    format!(
        "{{\"format\": \"clampwise.polygon/1\", \"units\": \"mm\", \"vertices\": [{}]}}",
        vs.join(",")
    )
}

#[test]
fn polygons_of_100000_vertices_are_read_in_seconds_and_larger_stop_at_the_bound() {
    let d = tmp();
    write(d.path(), "huge.json", &ring(200_000, 0.001));
    expect(&["validate", "huge.json"], d.path(), 2, "at most 100000");
    expect(&["inspect", "huge.json"], d.path(), 2, "100000");
    write(d.path(), "big.json", &ring(100_000, 0.001));
    expect(&["validate", "big.json"], d.path(), 0, "valid");
    expect(&["inspect", "big.json"], d.path(), 0, "");
    // grasp3's search is quadratic: it stops at its own bound.
    expect(&["grasp3", "big.json"], d.path(), 2, "at most 1000");
    // 100 000 edges of 10 mm crowded into a ring 10 mm wide: refused, not a hang.
    write(d.path(), "dense.json", &ring(100_000, 10.0));
    expect(&["validate", "dense.json"], d.path(), 2, "crowd");
}

/// A DXF profile: one closed LWPOLYLINE of `n` vertices on a circle of radius 50 mm, each
/// segment an arc of bulge `bulge` (flattened into chords at most 10° apart).
fn bulged_dxf(n: usize, bulge: f64) -> String {
    let mut s = String::from(
        "0\nSECTION\n2\nHEADER\n9\n$INSUNITS\n70\n4\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n",
    );
    s.push_str(&format!("0\nLWPOLYLINE\n8\n0\n90\n{n}\n70\n1\n"));
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        s.push_str(&format!(
            "10\n{:.9}\n20\n{:.9}\n42\n{bulge}\n",
            50.0 * a.cos(),
            50.0 * a.sin()
        ));
    }
    s.push_str("0\nENDSEC\n0\nEOF\n");
    s
}

/// A planar job on the profile `source`.
fn profile_job(dir: &Path, source: &str) {
    write(
        dir,
        "job.toml",
        &format!(
            "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[job]\nspace = \"planar\"\n\n\
             [[parts]]\nid = \"p\"\nsource = \"{source}\"\n\n[placement]\nrotation_step = 15.0\ntranslation_samples = 4\n"
        ),
    );
}

#[test]
fn plan_of_a_dxf_with_thousands_of_bulged_segments_stops_at_the_bound() {
    // 3000 arcs of bulge 0.3 (seven chords each, 21 000 vertices): this ran for minutes and
    // took gigabytes in the pin and clamp search. Now bad input at once, naming the bound;
    // a profile of a few bulged segments still plans.
    let d = tmp();
    write(d.path(), "bulges.dxf", &bulged_dxf(3000, 0.3));
    profile_job(d.path(), "bulges.dxf");
    let r = expect(
        &["plan", "job.toml", "-o", "out"],
        d.path(),
        2,
        "21000 vertices",
    );
    assert!(
        r.err.contains("bulges.dxf: profile:") && r.err.contains("at most 1000"),
        "{}",
        r.err
    );
    assert!(r.err.contains("(hint: simplify the outline"), "{}", r.err);
    assert!(!d.path().join("out").exists(), "nothing written");
    write(d.path(), "bulges.dxf", &bulged_dxf(20, 0.3));
    let r = run(&["plan", "job.toml", "-o", "out"], d.path());
    assert!(r.code == 0 || r.code == 1, "exit {}: {}", r.code, r.err);
    assert!(d.path().join("out/layout.json").is_file());
}

// --- validate and the commands agree ---------------------------------------------------

#[test]
fn a_normal_of_length_1e308_is_refused_everywhere() {
    let text = triangle_grasp("[0.0, -1.0]", "").replacen("[0.0, 1.0]", "[0.0, 1e308]", 1);
    grasp_refused_everywhere(&text, "contacts[0].normal");
}

#[test]
fn a_contact_far_from_its_torque_reference_is_refused_everywhere() {
    // 1e8 is within the coordinate bound but 1e8 characteristic lengths (ℓ = 1) from the
    // reference: the lever bound of the wrench map, checked by validate as by the commands.
    grasp_refused_everywhere(&triangle_grasp("[1e8, 0.0]", ""), "characteristic lengths");
}

#[test]
fn measure_batch_with_a_bad_line_exits_2_like_closure_batch() {
    let d = tmp();
    let good = triangle_grasp("[0.0, -1.0]", "").replace('\n', " ");
    let bad = triangle_grasp("[1e20, 0.0]", "").replace('\n', " ");
    write(d.path(), "b.jsonl", &format!("{good}\n{bad}\n"));
    let m = expect(
        &["measure", "--batch", "b.jsonl"],
        d.path(),
        2,
        "1 of 2 lines",
    );
    assert!(m.out.contains("\"line\":1") || m.out.contains("\"line\": 1"));
    expect(&["closure", "--batch", "b.jsonl"], d.path(), 2, "");
}

#[test]
fn cover_quality_1e308_is_bad_input() {
    let w = root().join("tests/data/doc/wrenches.json");
    let d = tmp();
    expect(
        &["cover", w.to_str().unwrap(), "--quality", "1e308"],
        d.path(),
        2,
        "--quality",
    );
}

#[test]
fn ngc_reader_refuses_two_elses_two_motions_and_negative_outputs() {
    let d = tmp();
    let part = root().join("examples/profile/profile.json");
    let part = part.to_str().unwrap();
    write(
        d.path(),
        "else.ngc",
        "#1 = 1\no100 if [#1 GT 0]\nG0 X1\no100 else\nG0 X2\no100 else\nG0 X3\no100 endif\nM2\n",
    );
    expect(
        &["simulate", "else.ngc", "--part", part],
        d.path(),
        2,
        "after o100 else",
    );
    write(d.path(), "motion.ngc", "G0 G1 X1 F100\nM2\n");
    expect(
        &["simulate", "motion.ngc", "--part", part],
        d.path(),
        2,
        "motion group",
    );
    write(d.path(), "pin.ngc", "M64 P-1\nM2\n");
    expect(&["simulate", "pin.ngc", "--part", part], d.path(), 2, "P-1");
}

// --- units -----------------------------------------------------------------------------

#[test]
fn a_grasp_in_metres_on_an_obj_read_as_mm_warns_with_both_units() {
    let d = tmp();
    // A 1 mm cube as OBJ (read as millimetres) and contacts half a metre away.
    write(
        d.path(),
        "cube.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
         f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n",
    );
    write(
        d.path(),
        "g.json",
        r#"{"format": "clampwise.grasp/1", "space": "spatial", "part": "cube.obj", "contacts": [
            {"point": [0.5, 0.25, 0.25], "normal": [-1, 0, 0], "model": "frictionless"},
            {"point": [0.0, 0.25, 0.25], "normal": [1, 0, 0], "model": "frictionless"}]}"#,
    );
    let r = run(&["closure", "g.json"], d.path());
    assert!(r.code == 0 || r.code == 1, "{}", r.err);
    assert!(
        r.err.contains("different units") && r.err.contains("mm"),
        "{}",
        r.err
    );
}

#[test]
fn a_job_in_metres_on_a_part_in_millimetres_is_infeasible_at_once_with_a_units_hint() {
    // The bracket (80 mm) read as 80 m: no orientation fits the table. This ran for hours
    // in the pin-contact search, whose reach grows with the part.
    let d = tmp();
    bracket_job(d.path(), "\n[mechanics]\nunits = \"m\"\n");
    let r = expect(
        &["plan", "job.toml", "-o", "out"],
        d.path(),
        1,
        "no placement",
    );
    assert!(r.out.contains("mechanics.units"), "{}", r.out);
}

// --- panic -----------------------------------------------------------------------------

#[test]
fn a_flat_stl_is_bad_input_and_a_part_smaller_than_the_tolerances_plans() {
    let d = tmp();
    // Two triangles back to back: closed, but no volume.
    write(
        d.path(),
        "flat.stl",
        "solid f\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 10 0 0\nvertex 0 10 0\nendloop\nendfacet\n\
         facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 10 0\nvertex 10 0 0\nendloop\nendfacet\nendsolid f\n",
    );
    expect(&["inspect", "flat.stl"], d.path(), 2, "flat, not a solid");
    let job = |src: &str| {
        format!("format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[[parts]]\nid = \"p\"\nsource = \"{src}\"\n")
    };
    write(d.path(), "flat.toml", &job("flat.stl"));
    expect(&["plan", "flat.toml", "-o", "o1"], d.path(), 2, "flat.stl");
    // A 10 nm cube (in mm: 1e-5), thinner than the section offsets of the pin search.
    let stl = crate::shapes::box_stl([0.0; 3], [1e-5; 3]);
    write(d.path(), "tiny.stl", &stl);
    write(d.path(), "tiny.toml", &job("tiny.stl"));
    let r = run(&["plan", "tiny.toml", "-o", "o2"], d.path());
    assert!(r.code == 0 || r.code == 1, "exit {}: {}", r.code, r.err);
}

// --- partial output: interrupted runs --------------------------------------------------

/// How an interrupted run left its output folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Left {
    /// Exactly the earlier run's files, byte for byte.
    Old,
    /// Exactly the complete new run, byte for byte.
    New,
    /// Killed (SIGKILL) among the renames that end a write section, the one window
    /// `src/signals.rs` documents: every file is the earlier run's or the new run's, and
    /// each output not yet the new one still waits under its temporary name.
    Renaming,
}

type Files = std::collections::BTreeMap<String, Vec<u8>>;

/// True for the names outputs are written under before they are put in place.
fn is_temporary(name: &str) -> bool {
    name.starts_with('.')
        && (name.ends_with(clampwise::report::outputs::TEMP_SUFFIX) || name.ends_with(".tmp"))
}

/// The folder's files apart from temporary names, as the earlier or the new run; panics
/// (naming the files of each) when it mixes the two.
fn left_as(dir: &Path, old: &Files, new: &Files, what: &str) -> (Left, Vec<String>) {
    let mut files = super::common::folder_bytes(dir);
    let temps: Vec<String> = files.keys().filter(|n| is_temporary(n)).cloned().collect();
    files.retain(|n, _| !is_temporary(n));
    let left = if files == *old {
        Left::Old
    } else if files == *new {
        Left::New
    } else if files
        .iter()
        .all(|(n, b)| old.get(n) == Some(b) || new.get(n) == Some(b))
        && new.iter().all(|(n, b)| {
            files.get(n) == Some(b)
                || temps
                    .iter()
                    .any(|t| t.trim_start_matches('.').starts_with(n.as_str()))
        })
    {
        Left::Renaming
    } else {
        let of = |n: &String, b: &Vec<u8>| match (old.get(n) == Some(b), new.get(n) == Some(b)) {
            (true, true) => "both",
            (true, false) => "old",
            (false, true) => "new",
            (false, false) => "neither",
        };
        let seen: Vec<String> = files
            .iter()
            .map(|(n, b)| format!("{n} ({})", of(n, b)))
            .collect();
        panic!("{what}: the folder mixes two runs: {seen:?}, temporary {temps:?}");
    };
    (left, temps)
}

/// `plan` of the profile example into `out` with `args`, the write section slowed by
/// `pause_ms` per file; `sig` is sent after `delay`. The exit code, `None` when the signal
/// killed it (SIGKILL).
fn plan_signalled(
    out: &Path,
    args: &[&str],
    pause_ms: u64,
    sig: i32,
    delay: Duration,
) -> Option<i32> {
    use std::process::{Command, Stdio};
    let job = root().join("examples/profile/job.toml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_clampwise"))
        .arg("plan")
        .arg(&job)
        .arg("-o")
        .arg(out)
        .args(args)
        .env(clampwise::signals::WRITE_PAUSE_ENV, pause_ms.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("run clampwise");
    std::thread::sleep(delay);
    // SAFETY: the child is not reaped yet, so its pid is still ours to signal.
    unsafe { libc::kill(child.id() as libc::pid_t, sig) };
    child.wait().expect("wait").code()
}

/// The earlier run (seed 1) and the new one (the job's seed) of the profile example, each
/// planned into a sibling of `d/out` (the paths in the layout are the same from there),
/// and the new run's wall time with the write section slowed by `pause_ms` per file.
fn two_runs(d: &Path, pause_ms: u64) -> (Files, Files, Duration) {
    let old_dir = d.join("old");
    let code = plan_signalled(&old_dir, &["--seed", "1"], 0, 0, Duration::ZERO);
    assert_eq!(code, Some(0), "the earlier run");
    let new_dir = d.join("new");
    let t = Instant::now();
    let code = plan_signalled(&new_dir, &[], pause_ms, 0, Duration::ZERO);
    let took = t.elapsed();
    assert_eq!(code, Some(0), "the new run");
    let (old, new) = (
        super::common::folder_bytes(&old_dir),
        super::common::folder_bytes(&new_dir),
    );
    assert_ne!(old, new, "the two runs must differ to tell them apart");
    // The new layout lists exactly the files of its run.
    let layout: serde_json::Value =
        serde_json::from_slice(&new["layout.json"]).expect("layout.json");
    let mut listed: Vec<String> = layout["outputs"]
        .as_array()
        .expect("outputs")
        .iter()
        .map(|v| v.as_str().expect("name").to_string())
        .collect();
    listed.sort();
    assert_eq!(listed, new.keys().cloned().collect::<Vec<_>>());
    (old, new, took)
}

#[test]
fn sigint_and_sigterm_leave_the_output_folder_as_the_old_run_or_the_complete_new_one() {
    // Signals at delays that sweep the whole run: the load, the planning, the write section
    // (slowed to 25 ms a file in the first sweep, as it is in the second) and the exit.
    let d = tmp();
    let out = d.path().join("out");
    let mut seen: Vec<(u64, i32, Left, Option<i32>)> = Vec::new();
    for pause_ms in [25, 0] {
        let (old, new, took) = two_runs(d.path(), pause_ms);
        let n = if pause_ms > 0 { 14 } else { 8 };
        for i in 0..n {
            let sig = if i % 2 == 0 {
                libc::SIGINT
            } else {
                libc::SIGTERM
            };
            let delay = took.mul_f64((i as f64 + 0.5) / n as f64 * 1.1);
            super::common::put_folder(&out, &old);
            let code = plan_signalled(&out, &[], pause_ms, sig, delay);
            let what = format!("signal {sig} after {delay:?} of a {took:?} run (exit {code:?})");
            let (left, temps) = left_as(&out, &old, &new, &what);
            assert!(temps.is_empty(), "{what}: temporary files left: {temps:?}");
            match left {
                // `None`: the signal's default action, before `main` installed the handler.
                Left::Old => assert!(code == Some(128 + sig) || code.is_none(), "{what}"),
                Left::New => assert!(code == Some(0) || code == Some(128 + sig), "{what}"),
                Left::Renaming => panic!("{what}: a deferred signal left the renames half done"),
            }
            seen.push((pause_ms, sig, left, code));
        }
    }
    // The sweep reached both sides: runs stopped before the folder changed, and runs whose
    // signal arrived in the slowed write section and waited for its end.
    assert!(seen.iter().any(|s| s.2 == Left::Old), "{seen:?}");
    assert!(
        seen.iter()
            .any(|s| s.0 > 0 && s.2 == Left::New && s.3 == Some(128 + s.1)),
        "no signal was deferred: {seen:?}"
    );
}

#[test]
fn sigkill_leaves_only_temporary_names_beside_one_run_and_the_next_run_removes_them() {
    // SIGKILL cannot be caught: killed while writing, the folder holds the earlier run plus
    // temporary names; killed among the closing renames (microseconds), some outputs are
    // already the new ones and the rest still wait under temporary names. Either way the
    // next run puts the folder right.
    let d = tmp();
    let out = d.path().join("out");
    let pause_ms = 25;
    let (old, new, took) = two_runs(d.path(), pause_ms);
    let n = 10;
    let mut temps_seen = 0;
    for i in 0..n {
        let delay = took.mul_f64((i as f64 + 0.5) / n as f64 * 1.1);
        super::common::put_folder(&out, &old);
        let code = plan_signalled(&out, &[], pause_ms, libc::SIGKILL, delay);
        let what = format!("SIGKILL after {delay:?} of a {took:?} run (exit {code:?})");
        let (left, temps) = left_as(&out, &old, &new, &what);
        if !temps.is_empty() {
            temps_seen += 1;
            assert_ne!(
                left,
                Left::New,
                "{what}: temporary names beside the new run"
            );
            // The next run puts the folder right: the new outputs, no temporary name.
            let code = plan_signalled(&out, &[], 0, 0, Duration::ZERO);
            assert_eq!(code, Some(0), "{what}: the rerun");
            let (left, temps) = left_as(&out, &old, &new, &what);
            assert_eq!(
                (left, temps),
                (Left::New, vec![]),
                "{what}: after the rerun"
            );
        }
    }
    assert!(temps_seen > 0, "no SIGKILL landed in the write section");
}

// --- found by the fuzz targets ---------------------------------------------------------

#[test]
fn a_urdf_declaring_the_reserved_xmlns_prefix_is_bad_input_not_a_panic() {
    // Found by the `urdf` target: a mutation of a xacro-generated robot whose root says
    // `xmlns:xmlns="…"` panicked inside the URDF reader's XML layer ("No namespace prefix
    // bound"), on `inspect` and `plan` alike. Bad input now, with the line.
    let d = tmp();
    write(
        d.path(),
        "r.urdf",
        "<?xml version=\"1.0\"?>\n<robot name=\"r\" xmlns:xmlns=\"http://www.ros.org/wiki/xacro\">\n\
         <link name=\"a\"><collision><geometry><box size=\"0.1 0.1 0.1\"/></geometry></collision></link>\n</robot>\n",
    );
    let r = expect(&["inspect", "r.urdf"], d.path(), 2, "xmlns:xmlns");
    assert!(r.err.contains("r.urdf: line 2:"), "{}", r.err);
    assert!(!r.err.contains("panicked"), "{}", r.err);
    write(
        d.path(),
        "job.toml",
        "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[[parts]]\nid = \"r\"\nsource = \"r.urdf\"\n",
    );
    expect(
        &["plan", "job.toml", "-o", "out"],
        d.path(),
        2,
        "reserved prefix",
    );
    assert!(!d.path().join("out").exists(), "nothing written");
    // A xacro namespace declared properly still reads.
    write(
        d.path(),
        "r.urdf",
        "<robot name=\"r\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n\
         <link name=\"a\"><collision><geometry><box size=\"0.1 0.1 0.1\"/></geometry></collision></link>\n</robot>\n",
    );
    expect(&["inspect", "r.urdf"], d.path(), 0, "");
    // The second crash, as the fuzz target wrote it: the declaration after an unclosed
    // `<!--` (with NUL bytes) that the XML layer did not read as a comment.
    let crash = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/bad/fuzz_urdf_unclosed_comment_xmlns.urdf");
    let crash = crash.to_str().expect("utf-8 path");
    let r = expect(&["inspect", crash], d.path(), 2, "xmlns:xmlns");
    assert!(!r.err.contains("panicked"), "{}", r.err);
}

/// Writes `dm1.stp` into `dir`: the shipped dm1 STEP part (the STEP target's seed that
/// its findings mutate) with each `(from, to)` replaced once; each must be found.
fn write_mutated_dm1(dir: &Path, edits: &[(&str, &str)]) {
    write_mutated_step(dir, "dm1-id-214.stp", "dm1.stp", edits);
}

/// Writes `name` in `dir`: the shipped STEP file `source` (tests/data/step) with each
/// `(from, to)` edit applied once (each must apply).
fn write_mutated_step(dir: &Path, source: &str, name: &str, edits: &[(&str, &str)]) {
    let mut text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/step")
            .join(source),
    )
    .expect("shipped STEP file");
    for (from, to) in edits {
        assert!(text.contains(from), "{source} has no {from:?}");
        text = text.replacen(from, to, 1);
    }
    write(dir, name, &text);
}

#[test]
fn a_step_face_the_tessellator_cannot_mesh_is_bad_input_naming_the_face_without_a_panic_message() {
    // Found by the `step` target: two mutations of the shipped dm1 part (a misspelt entity
    // name and one coordinate) make the truck tessellator index past a face boundary. The
    // loader catches it per face; the run is bad input naming the face, and the panic's
    // own message is not printed before the error.
    let d = tmp();
    write_mutated_dm1(
        d.path(),
        &[
            ("#1388=CARTESIAN_POINT('E12'", "#1388=CARTESIAN_P_INT('E12'"),
            (
                "#1416=CARTESIAN_POINT('F3',(0.295275590551181,-0.393700787401575,",
                "#1416=CARTESIAN_POINT('F3',(0.295275590551181,-0.393707087401575,",
            ),
        ],
    );
    let r = expect(&["inspect", "dm1.stp"], d.path(), 2, "tessellation failed");
    assert!(
        r.err.contains("dm1.stp: #1414 ADVANCED_FACE (line 1808)"),
        "{}",
        r.err
    );
    assert!(!r.err.contains("panicked"), "{}", r.err);
}

#[test]
fn a_step_b_spline_face_with_too_few_knots_is_bad_input_naming_the_face_without_a_panic_message() {
    // Found by the `step` target: one knot multiplicity of a B-spline face of the shipped
    // dm1 part lowered from 2 to 1 leaves a knot vector too short for the surface's degree,
    // and truck-geometry panics (an underflowing degree in the fuzz build). The panic is
    // inside the face's caught tessellation like the tessellator's own: bad input naming the
    // face, the panic's message not printed.
    let d = tmp();
    write_mutated_dm1(
        d.path(),
        &[(
            "#1400=B_SPLINE_SURFACE_WITH_KNOTS('F6',1,1,((#1396,#1398),(#1397,\r\n   #1399)),.PLANE_SURF.,.F.,.F.,.U.,(2,2)",
            "#1400=B_SPLINE_SURFACE_WITH_KNOTS('F6',1,1,((#1396,#1398),(#1397,\r\n   #1399)),.PLANE_SURF.,.F.,.F.,.U.,(1,2)",
        )],
    );
    let r = expect(&["inspect", "dm1.stp"], d.path(), 2, "tessellation failed");
    assert!(r.err.contains("dm1.stp: #1414 ADVANCED_FACE"), "{}", r.err);
    assert!(r.err.contains("knot vector"), "{}", r.err);
    assert!(!r.err.contains("panicked"), "{}", r.err);
}

#[test]
fn a_step_face_whose_tessellation_does_not_end_stops_at_the_time_budget() {
    // Found by the `step` target: one coordinate of the shipped dm1 part shuffled to 6983
    // (inches) sent truck's Delaunay refinement of a face into a run of over ten minutes;
    // the loader's time budget was only checked between faces. A face still tessellating at
    // the deadline is now abandoned: bad input naming the face, in the budget's time.
    let d = tmp();
    write_mutated_dm1(
        d.path(),
        &[(
            "#358=CARTESIAN_POINT('F4',(0.196850393700787,",
            "#358=CARTESIAN_POINT('F4',(006983.1593700787,",
        )],
    );
    // `run` holds every hostile case to 2 s.
    let r = expect(
        &["inspect", "dm1.stp", "--step-time-limit", "1"],
        d.path(),
        2,
        "over the time budget",
    );
    assert!(r.err.contains("ADVANCED_FACE"), "{}", r.err);
}

#[test]
fn a_step_constant_entity_reference_is_bad_input_with_its_line_not_a_panic() {
    // Found by the `step` target: a run of D's inserted into a circle's placement reference
    // of the shipped sg1 part (`#280` became `#DDD…D280`, a constant entity name) made the
    // STEP reader panic when truck resolved it ("ENTITY is only supported now").
    let d = tmp();
    write_mutated_step(
        d.path(),
        "sg1-c5-214.stp",
        "sg1.stp",
        &[(
            "#281=CIRCLE('generated circle',#280,30.)",
            &format!("#281=CIRCLE('generated circle',#{}280,30.)", "D".repeat(40)),
        )],
    );
    let r = expect(
        &["inspect", "sg1.stp"],
        d.path(),
        2,
        "is a constant or value-instance reference",
    );
    assert!(r.err.contains("sg1.stp: line 345"), "{}", r.err);
    assert!(r.err.contains("characters)"), "{}", r.err);
    assert!(!r.err.contains("panicked"), "{}", r.err);
}

#[test]
fn a_step_integer_past_64_bits_is_bad_input_with_its_line_not_a_panic() {
    // Found by the `step` target: 56 nines inserted before a face's name made the STEP
    // reader (ruststep) panic parsing the integer ("Failed to parse into integer").
    let d = tmp();
    let nines = "9".repeat(56);
    write_mutated_dm1(
        d.path(),
        &[(
            "#356=ADVANCED_FACE('F1'",
            &format!("#356=ADVANCED_FACE({nines}'F1'"),
        )],
    );
    let r = expect(
        &["inspect", "dm1.stp"],
        d.path(),
        2,
        "does not fit in a 64-bit integer",
    );
    assert!(r.err.contains("dm1.stp: line "), "{}", r.err);
}
