//! Issue 17 in the planner: `clampwise plan`'s gripper stage writes no program for a part
//! the gripper refuses or for a transfer that runs into the fixture, and records why in the
//! layout (`gripper_problem`), its warnings and the report.

use std::path::{Path, PathBuf};

use super::common::{clampwise, root, stderr, stdout};

/// The bracket example in `dir`, with `extra` lines added to its `[gripper]` section.
fn bracket_job(dir: &Path, extra: &str) -> PathBuf {
    let ex = root().join("examples/bracket");
    std::fs::copy(ex.join("bracket.stl"), dir.join("bracket.stl")).unwrap();
    let text = std::fs::read_to_string(ex.join("job.toml")).unwrap();
    let anchor = "direction = \"ccw\"\n";
    assert!(text.contains(anchor));
    let text = text.replacen(anchor, &format!("{anchor}{extra}\n"), 1);
    let job = dir.join("job.toml");
    std::fs::write(&job, text).unwrap();
    job
}

/// Plans `job` into `dir/out`: exit code, `--json` summary and the layout.
fn plan(job: &Path) -> (i32, serde_json::Value, serde_json::Value) {
    let out = job.parent().unwrap().join("out");
    let o = clampwise(
        &[
            "plan",
            job.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--json",
        ],
        None,
    );
    let code = o.status.code().unwrap_or(-1);
    let summary: serde_json::Value = serde_json::from_str(&stdout(&o))
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", stderr(&o)));
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("layout.json")).unwrap()).unwrap();
    (code, summary, layout)
}

#[test]
fn a_transfer_through_the_down_clamp_is_caught_and_no_program_is_written() {
    // The bracket's layout has a down clamp (E5) whose Ø24 mm post stands 160 mm tall at
    // (400, 400) mm. Picked with its origin at (200, 245) mm, the bracket (80 × 50 mm
    // footprint from its origin) crosses it on the straight G0 to its place at (440, 440) mm
    // (the post is under the footprint's middle when the origin passes (360, 375)); with the
    // jaws at a safe height of 110 mm (gripping 30 mm above the table) its bottom is at
    // 80 mm, 80 mm below the post's top. (The default safe height clears the tallest
    // element: 160 + 30 + 20 mm.)
    let dir = tempfile::tempdir().unwrap();
    let job = bracket_job(dir.path(), "pick = [200.0, 245.0]\nsafe_height = 110.0");
    let (code, summary, layout) = plan(&job);
    assert_eq!(code, 0, "the fixture layout itself is fine: {summary}");
    assert_eq!(layout["status"], "ok");
    let out = dir.path().join("out");
    assert!(
        !out.join("program.ngc").exists(),
        "a program that would crash was written"
    );
    assert!(layout.get("gripper").is_none());
    let outputs: Vec<&str> = layout["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(!outputs.contains(&"program.ngc"), "{outputs:?}");
    let p = &layout["gripper_problem"];
    assert_eq!(p["kind"], "transfer_collision", "{p}");
    assert_eq!(p["part"], "bracket");
    let hits = p["collisions"].as_array().unwrap();
    assert_eq!(hits.len(), 1, "only the post is tall enough: {hits:?}");
    let e5 = &layout["elements"].as_array().unwrap()[4];
    assert_eq!(e5["id"], "E5");
    assert_eq!(e5["kind"], "down-clamp");
    assert_eq!(hits[0]["element"], "E5");
    let at = hits[0]["at"].as_f64().unwrap();
    assert!(at > 0.4 && at < 0.9, "hit {at} of the way");
    let overlap = hits[0]["overlap_height"].as_f64().unwrap();
    assert!(
        (overlap - 0.080).abs() < 1e-9,
        "post top 160 mm − bottom 80 mm: {overlap}"
    );
    let reason = p["reason"].as_str().unwrap();
    assert!(
        reason.contains("E5") && reason.contains("raise gripper.safe_height above 190 mm"),
        "{reason}"
    );
    let warned = summary["warnings"].as_array().unwrap().iter().any(|w| {
        w.as_str()
            .unwrap()
            .starts_with("program.ngc was not written: the held part")
    });
    assert!(warned, "{summary}");
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("program.ngc was not written"));

    // Above the post (bottom at 200 − 30 = 170 mm) the same transfer clears it, and so does
    // the default safe height.
    for (extra, safe_z) in [("safe_height = 200.0", "200.000000"), ("", "210.000000")] {
        let dir2 = tempfile::tempdir().unwrap();
        let job2 = bracket_job(dir2.path(), &format!("pick = [200.0, 245.0]\n{extra}"));
        let (code, _, layout) = plan(&job2);
        assert_eq!(code, 0);
        assert!(
            layout.get("gripper_problem").is_none(),
            "{}",
            layout["gripper_problem"]
        );
        let program = std::fs::read_to_string(dir2.path().join("out/program.ngc")).unwrap();
        assert!(
            program.contains(&format!("#<safe_z> = {safe_z}  (height of rapid moves)")),
            "{extra}"
        );
        assert!(layout["gripper"]["transitions"].as_u64().unwrap() > 0);
    }
}

#[test]
fn the_profile_example_lifts_its_part_over_the_locators() {
    // The profile (8 mm thick, gripped at 4 mm) goes in between plate locators and side
    // clamps 40 mm tall: its default safe height clears them (40 + 4 + 20 mm), where the
    // part's own top alone (8 + 4 + 20 = 32 mm) would have swept it through E1, E2 and E4.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let job = root().join("examples/profile/job.toml");
    let o = clampwise(
        &["plan", job.to_str().unwrap(), "-o", out.to_str().unwrap()],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let program = std::fs::read_to_string(out.join("program.ngc")).unwrap();
    assert!(program.contains("#<safe_z> = 64.000000  (height of rapid moves)"));
    let dir2 = tempfile::tempdir().unwrap();
    let ex = root().join("examples/profile");
    for f in ["job.toml", "profile.dxf"] {
        std::fs::copy(ex.join(f), dir2.path().join(f)).unwrap();
    }
    let job2 = dir2.path().join("job.toml");
    let text = std::fs::read_to_string(&job2).unwrap().replace(
        "direction = \"cw\"\n",
        "direction = \"cw\"\nsafe_height = 32.0\n",
    );
    std::fs::write(&job2, text).unwrap();
    let (code, _, layout) = plan(&job2);
    assert_eq!(code, 0);
    let hits: Vec<&str> = layout["gripper_problem"]["collisions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["element"].as_str().unwrap())
        .collect();
    assert_eq!(hits, ["E1", "E2", "E4"]);
}

#[test]
fn a_part_the_gripper_refuses_gets_no_program_and_the_layout_says_why() {
    // The jaws grip the bracket's 12 mm wall; beams 7 mm apart (D12 = 14 mm) would pass
    // each other before the jaws reach it.
    let dir = tempfile::tempdir().unwrap();
    let job = bracket_job(dir.path(), "").to_path_buf();
    let text = std::fs::read_to_string(&job)
        .unwrap()
        .replace("beam_spacing = 0.8 ", "beam_spacing = 7.0 ");
    std::fs::write(&job, text).unwrap();
    let t = std::time::Instant::now();
    let (code, summary, layout) = plan(&job);
    assert_eq!(code, 0, "{summary}");
    assert!(!dir.path().join("out/program.ngc").exists());
    let p = &layout["gripper_problem"];
    assert_eq!(p["kind"], "refused", "{p}");
    let reason = p["reason"].as_str().unwrap();
    assert!(
        reason.contains("12.000 mm wide at its narrowest") && reason.contains("D12"),
        "{reason}"
    );
    assert!(
        t.elapsed().as_secs_f64() < 20.0,
        "refused at once: {:?}",
        t.elapsed()
    );
}
