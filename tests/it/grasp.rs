//! Grasp synthesis: optimal three-finger planar grasps (sweep against its brute-force twin,
//! analytic cases), two-finger grasps and finger gaiting.

use crate::common::{clampwise, stdout};
use clampwise::part::Polygon;
use clampwise::synth::grasp3::{
    optimal_grasps, FeasibleSegment, ForceModel, Grasp3Options, Grasp3Result, Method,
};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

fn polygon(vs: &[[f64; 2]]) -> Polygon {
    Polygon::new(vs.iter().map(|v| Vector2::new(v[0], v[1])).collect()).expect("valid polygon")
}

fn solve(p: &Polygon, method: Method, all: bool) -> Grasp3Result {
    optimal_grasps(
        p,
        &Grasp3Options {
            method,
            all,
            ..Grasp3Options::default()
        },
    )
    .expect("grasp3")
}

/// Regular n-gon of circumradius r centred at (cx, cy), first vertex at angle phase.
fn regular(n: usize, r: f64, cx: f64, cy: f64, phase: f64) -> Polygon {
    let vs: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let a = phase + 2.0 * PI * k as f64 / n as f64;
            [cx + r * a.cos(), cy + r * a.sin()]
        })
        .collect();
    polygon(&vs)
}

/// A random simple polygon: star-shaped about the origin; `kind` selects float coordinates,
/// convex (points on a circle), integer-grid coordinates (many parallel edges and collinear
/// vertices) or grid plus inserted collinear midpoints.
fn random_polygon(rng: &mut ChaCha8Rng, n: usize, kind: usize) -> Option<Polygon> {
    let mut angles: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..2.0 * PI)).collect();
    angles.sort_by(f64::total_cmp);
    let mut vs: Vec<[f64; 2]> = Vec::with_capacity(2 * n);
    for (k, &a) in angles.iter().enumerate() {
        // snap some angles to multiples of 15° (parallel and symmetric edges)
        let a = if kind >= 2 && k % 2 == 0 {
            (a / (PI / 12.0)).round() * (PI / 12.0)
        } else {
            a
        };
        let r = match kind {
            1 => 10.0,
            _ => rng.random_range(3.0..10.0),
        };
        let (mut x, mut y) = (r * a.cos(), r * a.sin());
        if kind >= 2 {
            x = x.round();
            y = y.round();
        }
        vs.push([x, y]);
    }
    if kind == 3 {
        // insert exact collinear midpoints on some edges
        let mut out = Vec::with_capacity(2 * vs.len());
        for k in 0..vs.len() {
            let p = vs[k];
            let q = vs[(k + 1) % vs.len()];
            out.push(p);
            if rng.random_bool(0.4) {
                out.push([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]);
            }
        }
        vs = out;
    }
    Polygon::new(vs.iter().map(|v| Vector2::new(v[0], v[1])).collect()).ok()
}

fn triple_set(r: &Grasp3Result) -> Vec<[usize; 3]> {
    let mut v: Vec<[usize; 3]> = r.grasps.iter().map(|g| g.edges).collect();
    v.sort_unstable();
    v
}

#[test]
fn sweep_matches_brute_on_500_random_polygons() {
    let mut rng = ChaCha8Rng::seed_from_u64(20260613);
    let mut done = 0;
    let mut with_grasp = 0;
    let mut degenerate = 0;
    let mut attempts = 0;
    while done < 520 {
        attempts += 1;
        assert!(attempts < 20_000, "could not generate polygons");
        let n = rng.random_range(3..=60usize);
        let kind = done % 4;
        let Some(p) = random_polygon(&mut rng, n, kind) else {
            continue;
        };
        if p.len() > 60 && kind != 3 {
            continue;
        }
        let b = solve(&p, Method::Brute, true);
        let s = solve(&p, Method::Sweep, true);
        let s1 = solve(&p, Method::Sweep, false);
        let ctx = format!(
            "polygon #{done} (kind {kind}, {} vertices): {:?}",
            p.len(),
            p.vertices()
        );
        assert_eq!(b.grasps.is_empty(), s.grasps.is_empty(), "{ctx}");
        assert_eq!(s.grasps.is_empty(), s1.grasps.is_empty(), "{ctx}");
        if let (Some(gb), Some(gs), Some(g1)) =
            (b.grasps.first(), s.grasps.first(), s1.grasps.first())
        {
            with_grasp += 1;
            assert!(
                (gb.rho - gs.rho).abs() <= 1e-12,
                "{ctx}: brute {} sweep {}",
                gb.rho,
                gs.rho
            );
            assert!((gb.rho - g1.rho).abs() <= 1e-12, "{ctx}");
            assert_eq!(triple_set(&b), triple_set(&s), "{ctx}");
            // the single answer is one of the optimal triples
            assert!(triple_set(&b).contains(&g1.edges), "{ctx}");
            for g in &s.grasps {
                assert!(g.immobilizing, "{ctx}");
                assert!(g.rho > 0.0);
            }
        }
        // parallel edges (repeated directions) make the arrangement degenerate
        let mut dirs: Vec<(i64, i64)> = (0..p.len())
            .map(|i| {
                let nrm = p.inward_normal(i);
                ((nrm.x * 1e9).round() as i64, (nrm.y * 1e9).round() as i64)
            })
            .collect();
        dirs.sort_unstable();
        let before = dirs.len();
        dirs.dedup();
        if dirs.len() < before {
            degenerate += 1;
        }
        done += 1;
    }
    assert!(with_grasp > 300, "only {with_grasp} polygons had a grasp");
    assert!(degenerate > 150, "only {degenerate} degenerate polygons");
}

#[test]
fn equilateral_triangle_grasps_at_the_midpoints() {
    let h = 3f64.sqrt() / 2.0;
    let p = polygon(&[[0.0, 0.0], [1.0, 0.0], [0.5, h]]);
    for method in [Method::Sweep, Method::Brute] {
        let r = solve(&p, method, false);
        let g = &r.grasps[0];
        assert!((g.rho - 0.5).abs() < 1e-12, "rho = {}", g.rho);
        assert_eq!(g.edges, [0, 1, 2]);
        let c = [0.5, h / 3.0];
        assert!((g.concurrency_point[0] - c[0]).abs() < 1e-9);
        assert!((g.concurrency_point[1] - c[1]).abs() < 1e-9);
        let mids = [[0.5, 0.0], [0.75, h / 2.0], [0.25, h / 2.0]];
        for (contact, mid) in g.contacts.iter().zip(&mids) {
            assert!((contact[0] - mid[0]).abs() < 1e-9, "{:?}", g.contacts);
            assert!((contact[1] - mid[1]).abs() < 1e-9, "{:?}", g.contacts);
        }
        assert!(g.immobilizing);
        assert!((g.alpha_max - 2.0 * PI / 3.0).abs() < 1e-12);
    }
}

/// Regular n-gon: the normals are n equally spaced directions and every slab contains the
/// centre, so the best triple leaves gaps of ⌈n/3⌉·2π/n at most and is feasible:
/// `ρ* = cos(π⌈n/3⌉/n)` (`ρ_max = sin(2π⌈n/3⌉/n)`); zero (no grasp) when n = 4.
#[test]
fn regular_polygons_match_the_closed_form() {
    for n in 3..=40usize {
        let p = regular(n, 2.5, 1.25, -3.0, 0.3);
        let k = n.div_ceil(3) as f64;
        let expect = (PI * k / n as f64).cos();
        for method in [Method::Sweep, Method::Brute] {
            let r = solve(&p, method, false);
            if n == 4 {
                assert!(r.grasps.is_empty(), "square has no grasp");
                continue;
            }
            let g = &r.grasps[0];
            assert!(
                (g.rho - expect).abs() < 1e-9,
                "n = {n}: {} vs {expect}",
                g.rho
            );
        }
        if n != 4 && n <= 24 {
            let a = solve(&p, Method::Sweep, true);
            let b = solve(&p, Method::Brute, true);
            assert_eq!(triple_set(&a), triple_set(&b), "n = {n}");
            if n % 3 == 0 {
                // exactly the n/3 rotations of every third edge
                assert_eq!(a.grasps.len(), n / 3, "n = {n}");
            }
        }
    }
}

#[test]
fn force_model_max_reports_sin_alpha() {
    let p = regular(5, 1.0, 0.0, 0.0, 0.0);
    let r = optimal_grasps(
        &p,
        &Grasp3Options {
            force_model: ForceModel::Max,
            ..Grasp3Options::default()
        },
    )
    .unwrap();
    let g = &r.grasps[0];
    assert!((g.rho - (4.0 * PI / 5.0).sin()).abs() < 1e-12);
    assert_eq!(g.rho, g.rho_max);
}

#[test]
fn feasible_segments_keep_fingers_off_the_sealing_face() {
    // Regular hexagon: the optimal triples are {0,2,4} and {1,3,5}. Forbid edge 0.
    let p = regular(6, 1.0, 0.0, 0.0, 0.0);
    let segs: Vec<FeasibleSegment> = (1..6)
        .map(|e| FeasibleSegment {
            edge: e,
            t0: 0.0,
            t1: 1.0,
        })
        .collect();
    for method in [Method::Sweep, Method::Brute] {
        let r = optimal_grasps(
            &p,
            &Grasp3Options {
                method,
                all: true,
                feasible: Some(segs.clone()),
                ..Grasp3Options::default()
            },
        )
        .unwrap();
        assert_eq!(triple_set(&r), vec![[1, 3, 5]]);
        assert!((r.grasps[0].rho - 0.5).abs() < 1e-12);
    }
    // Short pieces near the corners of an equilateral triangle: normals fine, but the slabs
    // of the pieces share no point.
    let h = 3f64.sqrt() / 2.0;
    let t = polygon(&[[0.0, 0.0], [1.0, 0.0], [0.5, h]]);
    let corner = vec![
        FeasibleSegment {
            edge: 0,
            t0: 0.0,
            t1: 0.1,
        },
        FeasibleSegment {
            edge: 1,
            t0: 0.0,
            t1: 0.1,
        },
        FeasibleSegment {
            edge: 2,
            t0: 0.0,
            t1: 0.1,
        },
    ];
    for method in [Method::Sweep, Method::Brute] {
        let r = optimal_grasps(
            &t,
            &Grasp3Options {
                method,
                feasible: Some(corner.clone()),
                ..Grasp3Options::default()
            },
        )
        .unwrap();
        assert!(r.grasps.is_empty());
        assert!(r.reason.as_deref().unwrap_or("").contains("slabs"));
    }
}

fn write_polygon(dir: &std::path::Path, name: &str, vs: &[[f64; 2]]) -> std::path::PathBuf {
    let doc = serde_json::json!({"format": "clampwise.polygon/1", "units": "m", "vertices": vs});
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}

#[test]
fn cli_rectangle_has_no_grasp_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_polygon(
        dir.path(),
        "rect.json",
        &[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
    );
    for method in ["sweep", "brute"] {
        let out = clampwise(
            &[
                "grasp3",
                path.to_str().unwrap(),
                "--json",
                "--method",
                method,
            ],
            None,
        );
        assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
        let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        assert_eq!(v["found"], false);
        assert!(v["reason"].as_str().unwrap().contains("positively span"));
    }
    let out = clampwise(&["grasp3", path.to_str().unwrap()], None);
    assert_eq!(out.status.code(), Some(1));
    assert!(stdout(&out).contains("no three-finger grasp"));
}

#[test]
fn cli_triangle_json_and_all() {
    let dir = tempfile::tempdir().unwrap();
    let h = 3f64.sqrt() / 2.0;
    let path = write_polygon(dir.path(), "tri.json", &[[0.0, 0.0], [1.0, 0.0], [0.5, h]]);
    let out = clampwise(&["grasp3", path.to_str().unwrap(), "--json"], None);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert!((v["rho"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    assert_eq!(v["edges"], serde_json::json!([0, 1, 2]));
    assert_eq!(v["contacts"].as_array().unwrap().len(), 3);
    assert_eq!(v["concurrency_point"].as_array().unwrap().len(), 2);
    assert_eq!(v["immobilizing"], true);
    assert_eq!(v["method"], "sweep");
    // hexagon --all: two optimal triples
    let hex: Vec<[f64; 2]> = (0..6)
        .map(|k| {
            let a = PI / 3.0 * k as f64;
            [a.cos(), a.sin()]
        })
        .collect();
    let path = write_polygon(dir.path(), "hex.json", &hex);
    let out = clampwise(
        &[
            "grasp3",
            path.to_str().unwrap(),
            "--json",
            "--all",
            "--force-model",
            "max",
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["grasps"].as_array().unwrap().len(), 2);
    assert_eq!(v["grasps"][0]["edges"], serde_json::json!([0, 2, 4]));
    assert!((v["rho"].as_f64().unwrap() - (2.0 * PI / 3.0).sin()).abs() < 1e-12);
    // --feasible inline: no finger on edge 0
    let out = clampwise(
        &[
            "grasp3",
            path.to_str().unwrap(),
            "--json",
            "--feasible",
            "[[1,0,1],[2,0,1],[3,0,1],[4,0,1],[5,0,1]]",
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["edges"], serde_json::json!([1, 3, 5]));
    // a bad segment is bad input
    let out = clampwise(
        &["grasp3", path.to_str().unwrap(), "--feasible", "[[9,0,1]]"],
        None,
    );
    assert_eq!(out.status.code(), Some(2));
}

// ---------------------------------------------------------------------------------------
// Two-finger frictional grasps (§1.4.1)

use crate::shapes::wedge;
use clampwise::part::TriMesh;
use clampwise::synth::grasp2::{two_finger_grasps, Grasp2Options};
use nalgebra::Point3;

fn face_with_normal(r: &clampwise::synth::grasp2::Grasp2Result, n: [f64; 3]) -> usize {
    r.faces
        .iter()
        .position(|f| (0..3).all(|k| (f.normal[k] - n[k]).abs() < 1e-9))
        .expect("face")
}

#[test]
fn cube_mu_02_has_exactly_the_three_opposite_pairs_with_full_regions() {
    let r = two_finger_grasps(
        &wedge(1.0, 1.0, 1.0, 0.0),
        &Grasp2Options {
            mu: 0.2,
            cone_points: 32,
        },
    )
    .unwrap();
    assert_eq!(r.faces.len(), 6);
    assert_eq!(r.pairs.len(), 3);
    for p in &r.pairs {
        let (a, b) = (&r.faces[p.faces[0]], &r.faces[p.faces[1]]);
        let dot: f64 = (0..3).map(|k| a.normal[k] * b.normal[k]).sum();
        assert!((dot + 1.0).abs() < 1e-12, "faces must be opposite");
        for k in 0..2 {
            assert!(
                (p.coverage[k] - 1.0).abs() < 1e-9,
                "coverage {:?}",
                p.coverage
            );
            // the region is the whole face: every corner of the face is a region corner
            let face = &r.faces[p.faces[k]];
            assert_eq!(face.polygon.len(), 4);
            for c in &face.polygon {
                assert!(
                    p.regions[k]
                        .iter()
                        .any(|q| (0..3).all(|i| (q[i] - c[i]).abs() < 1e-9)),
                    "face corner {c:?} missing from region {:?}",
                    p.regions[k]
                );
            }
        }
        assert!(
            p.margin_deg > 11.0,
            "the recommended line is along the normals"
        );
    }
}

#[test]
fn tilted_wedge_region_shrinks_as_theory_says() {
    let mu: f64 = 0.2;
    let phi = mu.atan();
    let h0 = 0.5;
    let opts = Grasp2Options {
        mu,
        cone_points: 64,
    };
    let mut last_cov = 1.1;
    for beta_deg in [0.0, 5.0, 11.0, 13.0, 15.0, 18.0, 21.0] {
        let beta = f64::to_radians(beta_deg);
        let r = two_finger_grasps(&wedge(1.0, 1.0, h0, beta), &opts).unwrap();
        let bottom = face_with_normal(&r, [0.0, 0.0, -1.0]);
        let top = r.faces.iter().position(|f| f.normal[2] > 0.5).unwrap();
        let pair = r
            .pairs
            .iter()
            .find(|p| p.faces == [bottom.min(top), bottom.max(top)])
            .expect("bottom/top pair");
        let k = if pair.faces[0] == bottom { 0 } else { 1 };
        let xmin = pair.regions[k]
            .iter()
            .map(|p| p[0])
            .fold(f64::INFINITY, f64::min);
        // theory: the region on the bottom is x ≥ h0·tan(β − φ) when β > φ, else all of it
        let expect = if beta > phi {
            h0 * (beta - phi).tan()
        } else {
            0.0
        };
        let slack = h0 * 0.002 + 1e-12; // inscribed pyramids lose a little cone angle
        assert!(
            xmin >= expect - 1e-9 && xmin <= expect + slack,
            "beta {beta_deg}: xmin {xmin}, theory {expect}"
        );
        assert!(pair.coverage[k] <= last_cov + 1e-12);
        last_cov = pair.coverage[k];
        assert!(pair.margin_deg > 0.0);
    }
    // beyond 2φ the cones cannot see each other
    let r = two_finger_grasps(&wedge(1.0, 1.0, h0, f64::to_radians(24.0)), &opts).unwrap();
    let bottom = face_with_normal(&r, [0.0, 0.0, -1.0]);
    let top = r.faces.iter().position(|f| f.normal[2] > 0.5).unwrap();
    assert!(!r
        .pairs
        .iter()
        .any(|p| p.faces.contains(&bottom) && p.faces.contains(&top)));
}

fn write_ascii_stl(path: &std::path::Path, m: &TriMesh) {
    std::fs::write(path, crate::shapes::mesh_stl(m)).unwrap();
}

#[test]
fn cli_grasp2_cube() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cube.stl");
    write_ascii_stl(&path, &wedge(10.0, 10.0, 10.0, 0.0));
    let out = clampwise(
        &["grasp2", path.to_str().unwrap(), "--mu", "0.2", "--json"],
        None,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        crate::common::stderr(&out)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["count"], 3);
    assert_eq!(v["pairs"][0]["regions"][0].as_array().unwrap().len(), 4);
    let out = clampwise(&["grasp2", path.to_str().unwrap(), "--mu", "0"], None);
    assert_eq!(out.status.code(), Some(2));
}

// ---------------------------------------------------------------------------------------
// Finger gaiting (§1.6.6, Lemma 1.6.2)

use clampwise::wrench::closure::{closure_of, ClosureOptions};
use clampwise::wrench::{body_wrench, BodyFrame, Space};
use nalgebra::{DVector, Vector3};

fn planar_wrench(p: [f64; 2], n: [f64; 2]) -> DVector<f64> {
    body_wrench(
        Space::Planar,
        &Point3::new(p[0], p[1], 0.0),
        &Vector3::new(n[0], n[1], 0.0),
        &BodyFrame::default(),
    )
}

fn in_closure(ws: &[DVector<f64>]) -> bool {
    let opts = ClosureOptions {
        diagnose: false,
        ..ClosureOptions::default()
    };
    closure_of(ws, 3, 3, &opts).unwrap().in_closure
}

#[test]
fn gait_regions_restore_closure_inside_and_not_outside() {
    let dir = tempfile::tempdir().unwrap();
    // an irregular convex hexagon
    let vs = [
        [0.0, 0.0],
        [3.0, -0.5],
        [4.5, 1.0],
        [4.0, 3.0],
        [1.5, 3.5],
        [-0.5, 2.0],
    ];
    let ppath = write_polygon(dir.path(), "hex.json", &vs);
    let poly = polygon(&vs);
    let n = poly.len();
    let point = |e: usize, t: f64| {
        let (a, b) = poly.edge(e);
        let p = a + (b - a) * t;
        [p.x, p.y]
    };
    let normal = |e: usize| {
        let m = poly.inward_normal(e);
        [m.x, m.y]
    };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut grasps_checked = 0;
    let mut inside_checked = 0;
    let mut outside_checked = 0;
    while grasps_checked < 4 {
        let fingers: Vec<(usize, f64)> = (0..4)
            .map(|_| (rng.random_range(0..n), rng.random_range(0.1..0.9)))
            .collect();
        let ws: Vec<DVector<f64>> = fingers
            .iter()
            .map(|&(e, t)| planar_wrench(point(e, t), normal(e)))
            .collect();
        if !in_closure(&ws) {
            continue;
        }
        grasps_checked += 1;
        let contacts: Vec<serde_json::Value> = fingers
            .iter()
            .map(|&(e, t)| serde_json::json!({"point": point(e, t), "normal": normal(e), "model": "frictionless"}))
            .collect();
        let doc = serde_json::json!({"format": "clampwise.grasp/1", "space": "planar", "contacts": contacts});
        let gpath = dir.path().join(format!("grasp{grasps_checked}.json"));
        std::fs::write(&gpath, doc.to_string()).unwrap();
        let out = clampwise(
            &[
                "gait",
                gpath.to_str().unwrap(),
                "--release",
                "0",
                "--part",
                ppath.to_str().unwrap(),
                "--json",
            ],
            None,
        );
        let v: serde_json::Value = serde_json::from_str(&stdout(&out))
            .unwrap_or_else(|_| panic!("{} {}", stdout(&out), crate::common::stderr(&out)));
        assert_eq!(v["grasp_in_closure"], true);
        assert_eq!(
            v["closure_without_finger"], false,
            "3 frictionless fingers never hold a planar part"
        );
        let regions = v["regions"].as_array().unwrap();
        assert_eq!(
            out.status.code(),
            Some(if regions.is_empty() { 1 } else { 0 })
        );
        // the released finger's own position is good (its wrench restores what it gave)
        let rest: Vec<DVector<f64>> = ws[1..].to_vec();
        for e in 0..n {
            let ts: Vec<[f64; 2]> = regions
                .iter()
                .filter(|r| r["element"] == e)
                .map(|r| [r["t"][0].as_f64().unwrap(), r["t"][1].as_f64().unwrap()])
                .collect();
            for k in 1..200 {
                let t = k as f64 / 200.0;
                let d = 1e-6;
                let inside = ts.iter().any(|r| t > r[0] + d && t < r[1] - d);
                let outside = ts.iter().all(|r| t < r[0] - d || t > r[1] + d);
                if !inside && !outside {
                    continue;
                }
                let mut w = rest.clone();
                w.push(planar_wrench(point(e, t), normal(e)));
                let c = in_closure(&w);
                if inside {
                    inside_checked += 1;
                    assert!(c, "edge {e} t {t}: inside a region but no closure");
                } else {
                    outside_checked += 1;
                    assert!(!c, "edge {e} t {t}: outside every region but closure");
                }
            }
        }
        let (e0, t0) = fingers[0];
        assert!(
            regions.iter().any(|r| r["element"] == e0
                && r["t"][0].as_f64().unwrap() <= t0
                && r["t"][1].as_f64().unwrap() >= t0),
            "the lifted finger's own place restores closure"
        );
    }
    assert!(
        inside_checked > 50 && outside_checked > 50,
        "{inside_checked} / {outside_checked}"
    );
}

#[test]
fn spatial_gait_regions_on_a_cube_restore_closure_inside_only() {
    use clampwise::synth::gait::{cone_facets, restoring_regions, Element};
    let cube = wedge(1.0, 1.0, 1.0, 0.0);
    let frame = BodyFrame {
        torque_reference: Point3::new(0.5, 0.5, 0.5),
        characteristic_length: 1.0,
    };
    let wrench = |p: &Point3<f64>, n: &Vector3<f64>| body_wrench(Space::Spatial, p, n, &frame);
    let closure6 = |ws: &[DVector<f64>]| {
        let opts = ClosureOptions {
            diagnose: false,
            ..ClosureOptions::default()
        };
        closure_of(ws, 6, 6, &opts).unwrap().in_closure
    };
    let sample = |rng: &mut ChaCha8Rng, t: usize| -> Point3<f64> {
        let [a, b, c] = cube.triangle(t);
        let (mut u, mut v): (f64, f64) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
        if u + v > 1.0 {
            u = 1.0 - u;
            v = 1.0 - v;
        }
        a + (b - a) * u + (c - a) * v
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // a random 7-finger frictionless closure grasp
    let (fingers, ws) = loop {
        let f: Vec<(Point3<f64>, Vector3<f64>)> = (0..7)
            .map(|_| {
                let t = rng.random_range(0..cube.triangles.len());
                (sample(&mut rng, t), -cube.triangle_normal(t))
            })
            .collect();
        let ws: Vec<DVector<f64>> = f.iter().map(|(p, n)| wrench(p, n)).collect();
        if closure6(&ws) {
            break (f, ws);
        }
    };
    let rest = ws[1..].to_vec();
    assert!(
        !closure6(&rest),
        "six frictionless fingers never hold a solid"
    );
    let facets = cone_facets(&rest, 6).unwrap();
    let els: Vec<Element> = (0..cube.triangles.len())
        .map(|t| Element {
            index: t,
            points: cube.triangle(t).to_vec(),
            normal: -cube.triangle_normal(t),
        })
        .collect();
    let regions = restoring_regions(Space::Spatial, &facets, &els, &frame);
    assert!(
        !regions.is_empty(),
        "the lifted finger's own place at least"
    );
    let (mut inside, mut outside) = (0, 0);
    for t in 0..cube.triangles.len() {
        let n = -cube.triangle_normal(t);
        let region = regions.iter().find(|r| r.element == t);
        for _ in 0..150 {
            let p = sample(&mut rng, t);
            // signed distance of p inside the convex region polygon (negative: outside)
            let depth = match region {
                None => -1.0,
                Some(r) => {
                    let pts: Vec<Vector3<f64>> = r
                        .points
                        .iter()
                        .map(|q| Vector3::new(q[0], q[1], q[2]))
                        .collect();
                    let k = pts.len();
                    let mut area_sign = Vector3::zeros();
                    for i in 0..k {
                        area_sign += pts[i].cross(&pts[(i + 1) % k]);
                    }
                    let up = if area_sign.dot(&n) >= 0.0 { n } else { -n };
                    (0..k)
                        .map(|i| {
                            let e = pts[(i + 1) % k] - pts[i];
                            let inward = up.cross(&e).normalize();
                            inward.dot(&(p.coords - pts[i]))
                        })
                        .fold(f64::INFINITY, f64::min)
                }
            };
            if depth.abs() < 1e-6 {
                continue;
            }
            let mut w = rest.clone();
            w.push(wrench(&p, &n));
            let c = closure6(&w);
            if depth > 0.0 {
                inside += 1;
                assert!(c, "triangle {t}, {p:?}: inside a region but no closure");
            } else {
                outside += 1;
                assert!(!c, "triangle {t}, {p:?}: outside every region but closure");
            }
        }
    }
    assert!(inside > 20 && outside > 20, "{inside} / {outside}");
    let _ = fingers;
}
