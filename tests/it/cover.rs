//! Randomized cover synthesis (chapter 4): MinCover, MaxScale, baselines, CLI.

use clampwise::measure::{largest_scale_points, Tolerance};
use clampwise::part::primitive::cuboid;
use clampwise::synth::cover::faces::{contact_candidates, sample_boundary};
use clampwise::synth::cover::find_cover::{find_cover, Mode};
use clampwise::synth::cover::{
    self, exhaustive_max_scale, exhaustive_min_cover, greedy_cover,
    oracle::Target,
    oracle::{measure_quality, recheck_quality},
    Candidates, CoverMeasure, CoverOptions, EngineOracle, OracleKind,
};
use clampwise::wrench::{BodyFrame, ContactModel, FrictionOptions};
use nalgebra::{DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{clampwise, stderr, stdout};

/// `ρ_L` recomputed from scratch by the measures module's engine (not the cover code).
fn recheck(c: &Candidates, idx: &[usize], target: &Target) -> f64 {
    if matches!(target, Target::Polytope(_)) {
        return measure_quality(&c.points_of(idx), target).unwrap();
    }
    let pts: Vec<DVector<f64>> = c.points_of(idx).into_iter().cloned().collect();
    largest_scale_points(&pts, target, &Tolerance::default())
        .bounds
        .lower
}

/// Frictionless contacts sampled on the unit cube: candidates in ℝ⁶.
fn cube_points(n: usize, seed: u64) -> Candidates {
    let mesh = cuboid(Vector3::new(2.0, 2.0, 2.0));
    let frame = BodyFrame::of_mesh(&mesh);
    let pts: Vec<_> = sample_boundary(&mesh, n, seed)
        .into_iter()
        .map(|p| (0, p))
        .collect();
    contact_candidates(
        &pts,
        ContactModel::Frictionless,
        &[frame],
        &FrictionOptions::default(),
    )
    .unwrap()
}

/// Frictionless contacts on the boundary of a regular hexagon: planar wrenches in ℝ³.
fn hexagon_points(n: usize, seed: u64) -> Candidates {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let corner = |k: usize| {
        let a = std::f64::consts::PI / 3.0 * k as f64;
        (a.cos(), a.sin())
    };
    let groups = (0..n)
        .map(|_| {
            let k = rng.random_range(0..6);
            let t: f64 = rng.random();
            let (a, b) = (corner(k), corner(k + 1));
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            let e = (b.0 - a.0, b.1 - a.1);
            let len = (e.0 * e.0 + e.1 * e.1).sqrt();
            let nrm = (-e.1 / len, e.0 / len); // inward (CCW polygon)
            vec![DVector::from_vec(vec![
                nrm.0,
                nrm.1,
                p.0 * nrm.1 - p.1 * nrm.0,
            ])]
        })
        .collect();
    Candidates::new(3, groups).unwrap()
}

fn log_bound(c: usize, d: usize) -> f64 {
    cover::size_bound(c, d)
}

#[test]
fn min_cover_stays_within_4cdlnc_of_the_exhaustive_optimum() {
    let mut report = Vec::new();
    for (d, make) in [
        (3usize, hexagon_points as fn(usize, u64) -> Candidates),
        (6, cube_points),
    ] {
        let mut tested = 0;
        for inst in 0..12u64 {
            let n = if d == 3 { 12 } else { 16 };
            let cands = make(n, 100 + inst);
            let all: Vec<usize> = (0..n).collect();
            let rho_u = recheck(&cands, &all, &Target::Ball);
            if rho_u <= 1e-6 {
                continue;
            }
            let target = 0.7 * rho_u;
            let o = EngineOracle::new(Target::Ball);
            let star = exhaustive_min_cover(&cands, &o, target)
                .unwrap()
                .expect("U covers");
            let c_star = star.len();
            assert!(recheck(&cands, &star, &Target::Ball) >= target * (1.0 - 1e-9));
            for seed in 0..3 {
                let r = cover::min_cover(
                    &cands,
                    &CoverMeasure::Ball,
                    target,
                    &CoverOptions::with_seed(seed),
                )
                .unwrap();
                assert!(r.found);
                let q = recheck(&cands, &r.indices, &Target::Ball);
                assert!(q >= target * (1.0 - 1e-9), "quality {q} < target {target}");
                assert!((q - r.quality).abs() < 1e-7, "{q} vs {}", r.quality);
                let q_before = recheck(&cands, &r.indices_before_pruning, &Target::Ball);
                assert!(q_before >= target * (1.0 - 1e-9));
                assert!(r.indices.len() >= c_star);
                assert!(
                    (r.indices_before_pruning.len() as f64)
                        <= log_bound(c_star, d).max(c_star as f64),
                    "cover of {} exceeds 4c*d ln c* = {}",
                    r.indices_before_pruning.len(),
                    log_bound(c_star, d)
                );
                report.push((d, c_star, r.indices.len(), r.indices_before_pruning.len()));
            }
            tested += 1;
        }
        assert!(
            tested >= 3,
            "only {tested} instances in closure for d = {d}"
        );
    }
    let exact = report.iter().filter(|r| r.1 == r.2).count();
    let worst = report
        .iter()
        .map(|r| r.2 as f64 / r.1 as f64)
        .fold(0.0, f64::max);
    eprintln!(
        "cover vs exhaustive optimum: {} runs, pruned size = c* in {exact}, worst ratio {worst:.2}; runs (d, c*, pruned, before): {report:?}",
        report.len()
    );
}

#[test]
fn max_scale_reaches_the_exhaustive_optimum_of_seven_fingers_on_a_cube() {
    // Find an instance in closure.
    let (cands, best) = (0..20u64)
        .find_map(|s| {
            let c = cube_points(14, 500 + s);
            let o = EngineOracle::new(Target::Ball);
            let (set, q) = exhaustive_max_scale(&c, &o, 7).unwrap()?;
            (q > 1e-6).then_some((c, (set, q)))
        })
        .expect("a sample of 14 cube points with a closure 7-subset");
    let (opt_set, rho_star) = best;
    assert!((recheck(&cands, &opt_set, &Target::Ball) - rho_star).abs() < 1e-7);
    for seed in 0..3 {
        let r = cover::max_scale(
            &cands,
            &CoverMeasure::Ball,
            7,
            &CoverOptions::with_seed(seed),
        )
        .unwrap();
        let q = recheck(&cands, &r.indices, &Target::Ball);
        assert!(
            q >= rho_star - 1e-9,
            "MaxScale reached {q} < ρ*(7) = {rho_star}"
        );
        assert!((r.indices_before_pruning.len() as f64) <= log_bound(7, 6));
    }
}

#[test]
fn max_scale_with_real_sampling_reaches_rho_star_in_r3() {
    // n = 60 unit vectors in ℝ³, c = 4: s = 4cd ln c ≈ 66.5, so FIND COVER's samples are
    // proper subsets (E|R| ≈ 40 at uniform weights); Lemma 4.2.4 guarantees ρ*(4) within I
    // successful iterations. `max_scale` itself takes U here (s ≥ n: no sample scales
    // better), so the round is run directly.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let pts: Vec<DVector<f64>> = (0..60)
        .map(|_| DVector::from_fn(3, |_, _| rng.random_range(-1.0..1.0)).normalize())
        .collect();
    let cands = Candidates::from_points(3, pts).unwrap();
    let o = EngineOracle::new(Target::Ball);
    let (_, rho_star) = exhaustive_max_scale(&cands, &o, 4).unwrap().unwrap();
    assert!(rho_star > 0.0);
    for seed in 0..2 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let opts = CoverOptions::with_seed(seed);
        let out = find_cover(&cands, &o, 4, Mode::MaxScale, &opts, &mut rng).unwrap();
        let best = out.cover.expect("MaxScale keeps its best sample");
        assert!(best.len() < cands.len(), "a proper subset: {}", best.len());
        let q = recheck(&cands, &best, &Target::Ball);
        assert!(q >= rho_star - 1e-9, "best sample {q} < {rho_star}");
        let r = cover::max_scale(
            &cands,
            &CoverMeasure::Ball,
            4,
            &CoverOptions::with_seed(seed),
        )
        .unwrap();
        let q = recheck(&cands, &r.indices, &Target::Ball);
        eprintln!(
            "MaxScale c=4: ρ* = {rho_star:.4}, found {q:.4} with {} (before pruning {}), {} iterations ({} successful, limit {})",
            r.indices.len(),
            r.indices_before_pruning.len(),
            r.iterations,
            r.successful_iterations,
            r.rounds[0].limit
        );
        assert!(q >= rho_star - 1e-9, "{q} < {rho_star}");
    }
}

#[test]
fn greedy_baseline_and_randomized_cover_both_reach_the_target() {
    let cands = cube_points(60, 7);
    let all: Vec<usize> = (0..cands.len()).collect();
    let rho_u = recheck(&cands, &all, &Target::Ball);
    assert!(rho_u > 0.0);
    let target = 0.6 * rho_u;
    let o = EngineOracle::new(Target::Ball);
    let g = greedy_cover(&cands, &o, Some(target), None).unwrap();
    assert!(g.reached);
    assert!(recheck(&cands, &g.indices, &Target::Ball) >= target * (1.0 - 1e-9));
    assert!(g.seed_size >= 1 && g.seed_size <= g.order.len());
    let r = cover::min_cover(
        &cands,
        &CoverMeasure::Ball,
        target,
        &CoverOptions::with_seed(1),
    )
    .unwrap();
    assert!(recheck(&cands, &r.indices, &Target::Ball) >= target * (1.0 - 1e-9));
    eprintln!(
        "n=60 cube: greedy {} (seed {}), randomized {} (before pruning {})",
        g.indices.len(),
        g.seed_size,
        r.indices.len(),
        r.indices_before_pruning.len()
    );
}

#[test]
fn polytope_measures_agree_between_oracles() {
    let cands = cube_points(40, 3);
    for measure in [
        CoverMeasure::Axes,
        CoverMeasure::Task(vec![DVector::from_vec(vec![0.0, 0.0, -1.0, 0.2, 0.0, 0.0])]),
    ] {
        let all: Vec<usize> = (0..cands.len()).collect();
        let l_set = measure.target(&cands).unwrap();
        let rho_u = recheck(&cands, &all, &l_set);
        assert!(rho_u > 0.0, "{}", measure.name());
        let target = 0.5 * rho_u;
        for kind in [OracleKind::LpRay, OracleKind::Engine] {
            let opts = CoverOptions {
                oracle: kind,
                ..CoverOptions::with_seed(2)
            };
            let r = cover::min_cover(&cands, &measure, target, &opts).unwrap();
            let q = recheck(&cands, &r.indices, &l_set);
            assert!(
                q >= target * (1.0 - 1e-6),
                "{} {kind:?}: {q} < {target}",
                measure.name()
            );
        }
    }
}

#[test]
fn two_bodies_in_r12_with_ball_k() {
    let mesh = cuboid(Vector3::new(2.0, 1.0, 1.0));
    let frame = BodyFrame::of_mesh(&mesh);
    let mut pts = Vec::new();
    for body in 0..2 {
        for p in sample_boundary(&mesh, 12, 40 + body as u64) {
            pts.push((body, p));
        }
    }
    let cands = contact_candidates(
        &pts,
        ContactModel::Coulomb { mu: 0.5 },
        &[frame, BodyFrame { ..frame }],
        &FrictionOptions {
            cone_points: 4,
            ..FrictionOptions::default()
        },
    )
    .unwrap();
    assert_eq!(cands.dim, 12);
    let all: Vec<usize> = (0..cands.len()).collect();
    for measure in [CoverMeasure::Ball, CoverMeasure::BallK { block: 6 }] {
        let l_set = measure.target(&cands).unwrap();
        // Exact values in ℝ¹² are expensive: the cover code's certified lower bound for U,
        // and the measures engine's early stop to certify the cover.
        let rho_u = cover::quality(&cands, &all, &l_set).unwrap();
        assert!(rho_u > 0.0);
        let target = 0.5 * rho_u;
        let r = cover::min_cover(&cands, &measure, target, &CoverOptions::with_seed(3)).unwrap();
        let (q, _) = recheck_quality(&cands.points_of(&r.indices), &l_set, Some(target)).unwrap();
        assert!(q >= target * (1.0 - 1e-9), "{q} < {target}");
        // A frictional candidate is never split: each index is a whole contact.
        assert!(r.indices.iter().all(|&i| i < 24));
        let bodies: Vec<usize> = r.indices.iter().map(|&i| pts[i].0).collect();
        assert!(bodies.contains(&0) && bodies.contains(&1));
    }
}

fn write_wrenches(dir: &std::path::Path, cands: &Candidates) -> std::path::PathBuf {
    let mut points = Vec::new();
    let mut groups = Vec::new();
    for g in &cands.groups {
        let mut ids = Vec::new();
        for w in g {
            ids.push(points.len());
            points.push(w.iter().copied().collect::<Vec<f64>>());
        }
        groups.push(ids);
    }
    let doc = serde_json::json!({"format": "clampwise.wrenches/1", "dim": cands.dim,
        "points": points, "groups": groups});
    let path = dir.join("w.json");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    path
}

#[test]
fn cli_is_deterministic_and_rechecks_quality() {
    let dir = tempfile::tempdir().unwrap();
    let cands = cube_points(50, 11);
    let path = write_wrenches(dir.path(), &cands);
    let all: Vec<usize> = (0..cands.len()).collect();
    let target = 0.5 * recheck(&cands, &all, &Target::Ball);
    let t = format!("{target}");
    let p = path.to_str().unwrap();
    let run = |seed: &str| {
        clampwise(
            &["cover", p, "--quality", &t, "--seed", seed, "--json"],
            None,
        )
    };
    let a = run("5");
    let b = run("5");
    assert_eq!(a.status.code(), Some(0), "{}", stderr(&a));
    assert_eq!(a.stdout, b.stdout, "same seed, different output");
    for o in [&a, &run("6")] {
        let v: serde_json::Value = serde_json::from_str(&stdout(o)).unwrap();
        for key in [
            "indices",
            "size",
            "size_before_pruning",
            "quality",
            "target",
            "measure",
            "dim",
            "iterations",
            "successful_iterations",
            "bound",
            "seed",
        ] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        let idx: Vec<usize> = v["indices"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(v["size"].as_u64().unwrap() as usize, idx.len());
        let q = v["quality"].as_f64().unwrap();
        assert!((recheck(&cands, &idx, &Target::Ball) - q).abs() < 1e-9);
        assert!(q >= target * (1.0 - 1e-9));
        assert_eq!(v["dim"], 6);
    }
    // MaxScale mode.
    let m = clampwise(&["cover", p, "--size", "8", "--json"], None);
    assert_eq!(m.status.code(), Some(0), "{}", stderr(&m));
    let v: serde_json::Value = serde_json::from_str(&stdout(&m)).unwrap();
    assert!(v["quality"].as_f64().unwrap() > 0.0);
}

#[test]
fn cli_says_when_no_cover_exists() {
    let dir = tempfile::tempdir().unwrap();
    let cands = cube_points(30, 12);
    let path = write_wrenches(dir.path(), &cands);
    let o = clampwise(&["cover", path.to_str().unwrap(), "--quality", "5"], None);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("no cover exists among these candidates"),
        "{out}"
    );
    assert!(out.contains("reach ball quality"), "{out}");
    // Bad input: exit 2 naming the file.
    std::fs::write(
        dir.path().join("bad.json"),
        "{\"dim\": 3, \"points\": [[1, 2]]}",
    )
    .unwrap();
    let o = clampwise(
        &[
            "cover",
            dir.path().join("bad.json").to_str().unwrap(),
            "--quality",
            "0.1",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.json"), "{}", stderr(&o));
}

#[test]
fn cli_reads_grasp_documents_with_friction() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = cuboid(Vector3::new(2.0, 2.0, 2.0));
    let contacts: Vec<serde_json::Value> = sample_boundary(&mesh, 24, 21)
        .iter()
        .map(|p| {
            serde_json::json!({"point": [p.point.x, p.point.y, p.point.z],
                "normal": [p.normal.x, p.normal.y, p.normal.z], "model": "coulomb", "mu": 0.4})
        })
        .collect();
    let doc = serde_json::json!({"format": "clampwise.grasp/1", "space": "spatial",
        "contacts": contacts, "cone_points": 6});
    let path = dir.path().join("g.json");
    std::fs::write(&path, doc.to_string()).unwrap();
    let o = clampwise(
        &[
            "cover",
            path.to_str().unwrap(),
            "--size",
            "4",
            "--json",
            "--seed",
            "2",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["candidates"], 24);
    assert!(v["indices"]
        .as_array()
        .unwrap()
        .iter()
        .all(|i| i.as_u64().unwrap() < 24));
    assert!(v["quality"].as_f64().unwrap() > 0.0);
}

#[test]
fn faces_version_compared_with_a_fixed_boundary_sample() {
    use clampwise::synth::cover::faces::face_cover;
    let mesh = clampwise::synth::cover::faces::l_bracket_mesh();
    let frame = BodyFrame::of_mesh(&mesh);
    let o = EngineOracle::new(Target::Ball);
    let c = 8;
    let mut face_q = Vec::new();
    let mut sample_q = Vec::new();
    let mut face_secs = 0.0;
    for seed in 0..3 {
        let t0 = std::time::Instant::now();
        let f = face_cover(
            &mesh,
            &frame,
            &Target::Ball,
            &o,
            c,
            None,
            &CoverOptions::with_seed(seed),
        )
        .unwrap();
        face_secs += t0.elapsed().as_secs_f64();
        assert!(f.found, "{f:?}");
        eprintln!(
            "seed {seed}: {} fingers ({} before pruning), {} iterations ({} successful), {} regions",
            f.contacts.len(),
            f.size_before_pruning,
            f.iterations,
            f.successful_iterations,
            f.regions
        );
        // Every finger lies on a triangle of the part, pushing along its inward normal.
        for (p, n) in &f.contacts {
            let p = nalgebra::Point3::new(p[0], p[1], p[2]);
            let n = Vector3::new(n[0], n[1], n[2]);
            let on_face = (0..mesh.triangles.len()).any(|t| {
                let [a, b, c] = mesh.triangle(t);
                let cr = (b - a).cross(&(c - a));
                let area2 = cr.norm();
                if area2 <= 1e-12 {
                    return false;
                }
                let inward = -cr / area2;
                if (inward - n).norm() > 1e-9 || (p - a).dot(&inward).abs() > 1e-9 {
                    return false;
                }
                // Barycentric coordinates of p, all in [0, 1].
                let wa = (c - b).cross(&(p - b)).dot(&cr) / (area2 * area2);
                let wb = (a - c).cross(&(p - c)).dot(&cr) / (area2 * area2);
                let wc = 1.0 - wa - wb;
                [wa, wb, wc].iter().all(|&w| w >= -1e-9)
            });
            assert!(
                on_face,
                "contact {p:?} with normal {n:?} is not on a face of the part"
            );
        }
        // Re-check from scratch with the measures module.
        let pts: Vec<DVector<f64>> = f
            .contacts
            .iter()
            .map(|(p, n)| {
                let p = nalgebra::Point3::new(p[0], p[1], p[2]);
                let n = Vector3::new(n[0], n[1], n[2]);
                let t = (p - frame.torque_reference).cross(&n) / frame.characteristic_length;
                DVector::from_iterator(6, n.iter().chain(t.iter()).copied())
            })
            .collect();
        let refs: Vec<&DVector<f64>> = pts.iter().collect();
        let q = measure_quality(&refs, &Target::Ball).unwrap();
        assert!((q - f.quality).abs() < 1e-7, "{q} vs {}", f.quality);
        face_q.push(q);
        // The fixed sample: as many boundary points as the part has triangles × 4.
        let pts: Vec<_> = sample_boundary(&mesh, 4 * mesh.triangles.len(), 70 + seed)
            .into_iter()
            .map(|p| (0, p))
            .collect();
        let cands = contact_candidates(
            &pts,
            ContactModel::Frictionless,
            &[frame],
            &FrictionOptions::default(),
        )
        .unwrap();
        let r = cover::max_scale(
            &cands,
            &CoverMeasure::Ball,
            c,
            &CoverOptions::with_seed(seed),
        )
        .unwrap();
        sample_q.push(recheck(&cands, &r.indices, &Target::Ball));
    }
    eprintln!(
        "MaxScale c = {c} on the L-bracket: faces {face_q:?} ({face_secs:.2} s), fixed sample {sample_q:?}"
    );
    // Fingers may go anywhere on the faces: for every seed the face version reaches at
    // least the quality of the fixed sample (measured: about 0.515 against 0.27–0.34).
    for (f, s) in face_q.iter().zip(&sample_q) {
        assert!(
            *f > 0.0 && *f >= *s,
            "faces {face_q:?} vs fixed sample {sample_q:?}"
        );
    }
}
