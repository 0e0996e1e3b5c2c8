//! Grasp quality measures: analytic cases from the thesis, cross-checks against facet
//! enumeration and a direct search, invariances (proptest), and the `measure` command.

use std::f64::consts::PI;

use clampwise::measure::ball::{ball_by_enumeration, minkowski_points, scale_by_enumeration};
use clampwise::measure::ellipsoid::{ball_at, ellipsoid_measure, ellipsoid_search, solve_socp};
use clampwise::measure::engine::{self, SupportSet};
use clampwise::measure::hull::ConvexHull;
use clampwise::measure::polytope::{boundary_wrenches, scale_by_lp};
use clampwise::measure::{
    largest_scale, largest_scale_points, largest_scale_points_until, measure, ForceModel,
    MeasureKind, MeasureOptions, Target, Tolerance,
};
use clampwise::wrench::closure::ClosureOptions;
use clampwise::wrench::{
    BodyFrame, ConeApprox, Contact, ContactModel, FrictionOptions, Space, WrenchSystem,
};
use nalgebra::{DVector, Point3, Rotation3, Vector3};
use proptest::prelude::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{clampwise, stdout};

fn contact(p: [f64; 3], n: [f64; 3], mu: f64) -> Contact {
    let n = Vector3::from(n).normalize();
    Contact {
        model: if mu > 0.0 {
            ContactModel::Coulomb { mu }
        } else {
            ContactModel::Frictionless
        },
        ..Contact::frictionless(Point3::from(p), n)
    }
}

fn system(
    space: Space,
    cs: &[Contact],
    frame: BodyFrame,
    friction: FrictionOptions,
) -> WrenchSystem {
    WrenchSystem::new(space, cs, &[frame], &friction).expect("valid contacts")
}

fn ball(sys: &WrenchSystem, model: &ForceModel) -> f64 {
    largest_scale(sys, model, &Target::Ball, &Tolerance::default())
        .unwrap()
        .bounds
        .value
}

fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-3)
}

/// A random point on the surface of the box `[-h, h]` with its inward normal.
fn box_point(rng: &mut ChaCha8Rng, h: [f64; 3], face: usize) -> ([f64; 3], [f64; 3]) {
    let axis = face / 2;
    let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
    let mut p = [0.0; 3];
    for (k, pk) in p.iter_mut().enumerate() {
        *pk = rng.random_range(-h[k]..h[k]);
    }
    p[axis] = sign * h[axis];
    let mut n = [0.0; 3];
    n[axis] = -sign;
    (p, n)
}

/// Random spatial contacts on a box.
fn random_box_grasp(rng: &mut ChaCha8Rng, n: usize, mu: f64) -> Vec<Contact> {
    let h = [1.0, 0.7, 0.5];
    (0..n)
        .map(|i| {
            let face = if i < 6 { i } else { rng.random_range(0..6) };
            let (p, nn) = box_point(rng, h, face);
            contact(p, nn, mu)
        })
        .collect()
}

/// Random planar contacts on the square [-1, 1]².
fn random_square_grasp(rng: &mut ChaCha8Rng, n: usize, mu: f64) -> Vec<Contact> {
    (0..n)
        .map(|i| {
            let face = if i < 4 { i } else { rng.random_range(0..4) };
            let axis = face / 2;
            let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
            let mut p = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.0,
            ];
            p[axis] = sign;
            let mut nn = [0.0; 3];
            nn[axis] = -sign;
            contact(p, nn, mu)
        })
        .collect()
}

fn points_of(sys: &WrenchSystem) -> Vec<DVector<f64>> {
    sys.all_wrenches().cloned().collect()
}

// ---------------------------------------------------------------------------------------
// Analytic cases

/// §3.2.1: three normals with largest angle α_max give ρ_con = cos(α_max/2) and
/// ρ_max = sin α_max in the force plane. 120° apart: ρ = cos 60° = 0.5.
#[test]
fn three_normals_give_cos_half_alpha_and_sin_alpha() {
    for angles in [
        [0.0, 120.0, 240.0],
        [0.0, 150.0, 260.0],
        [10.0, 140.0, 250.0],
    ] {
        let ns: Vec<DVector<f64>> = angles
            .iter()
            .map(|a: &f64| DVector::from_vec(vec![a.to_radians().cos(), a.to_radians().sin()]))
            .collect();
        let gaps = [
            angles[1] - angles[0],
            angles[2] - angles[1],
            360.0 - angles[2] + angles[0],
        ];
        let amax = gaps.iter().cloned().fold(0.0, f64::max).to_radians();
        let con = largest_scale_points(&ns, &Target::Ball, &Tolerance::default());
        assert!(con.bounds.exact && con.confirmed);
        assert!(
            (con.bounds.value - (amax / 2.0).cos()).abs() < 1e-12,
            "{:?}",
            con.bounds
        );
        let groups: Vec<Vec<DVector<f64>>> = ns.iter().map(|n| vec![n.clone()]).collect();
        let max = engine::run(
            &SupportSet::minkowski(&groups),
            &Target::Ball,
            &Tolerance::default(),
            None,
        );
        assert!(
            (max.bounds.value - amax.sin()).abs() < 1e-12,
            "{:?} vs {}",
            max.bounds,
            amax.sin()
        );
    }
    // The same grasp as a planar wrench system with ℓ = 1 and the torque reference at the
    // concurrency point: all torques vanish, so the full wrench set is flat — no torque
    // closure (the thesis sacrifices torque closure in §3.2.1).
    let cs: Vec<Contact> = (0..3)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / 3.0;
            contact([t.cos(), t.sin(), 0.0], [-t.cos(), -t.sin(), 0.0], 0.0)
        })
        .collect();
    let sys = system(
        Space::Planar,
        &cs,
        BodyFrame::default(),
        FrictionOptions::default(),
    );
    let r = largest_scale(&sys, &ForceModel::Sum, &Target::Ball, &Tolerance::default()).unwrap();
    assert!(!r.closure);
    assert_eq!(r.bounds.value, 0.0);
    assert!(r.separating.unwrap()[2].abs() > 0.999);
}

/// The square of Fig. 2.1: fingers at a = (−2,−1), c = (2,1) with friction angle φ and
/// frictionless b = (0,−2), d = (0,2); ℓ = 1, reference at the origin.
fn fig21(phi: f64, approx: ConeApprox) -> WrenchSystem {
    let mu = phi.tan();
    let cs = [
        contact([-2.0, -1.0, 0.0], [1.0, 0.0, 0.0], mu),
        contact([0.0, -2.0, 0.0], [0.0, 1.0, 0.0], 0.0),
        contact([2.0, 1.0, 0.0], [-1.0, 0.0, 0.0], mu),
        contact([0.0, 2.0, 0.0], [0.0, -1.0, 0.0], 0.0),
    ];
    system(
        Space::Planar,
        &cs,
        BodyFrame::default(),
        FrictionOptions {
            cone_points: 33,
            approx,
        },
    )
}

#[test]
fn fig21_square_closure_threshold_and_edges_only_underestimate() {
    let t = 0.5f64.atan();
    let below = fig21(t - 0.02, ConeApprox::UnitForces);
    let above = fig21(t + 0.02, ConeApprox::UnitForces);
    assert_eq!(ball(&below, &ForceModel::Sum), 0.0);
    assert!(ball(&above, &ForceModel::Sum) > 0.0);
    // Unit forces: the ball grows (weakly) with φ; edges-only falls for large φ.
    let phis: Vec<f64> = (0..=10)
        .map(|i| t + 0.05 + i as f64 * (1.45 - t - 0.05) / 10.0)
        .collect();
    let unit: Vec<f64> = phis
        .iter()
        .map(|&p| ball(&fig21(p, ConeApprox::UnitForces), &ForceModel::Sum))
        .collect();
    let edges: Vec<f64> = phis
        .iter()
        .map(|&p| ball(&fig21(p, ConeApprox::EdgesOnly), &ForceModel::Sum))
        .collect();
    // The true measure grows with φ; the discretization may lose at most its loss factor.
    for (w, p) in unit.windows(2).zip(&phis[1..]) {
        let loss = (p / 32.0).cos();
        assert!(
            w[1] >= w[0] * loss - 1e-12,
            "unit-force ball must not fall: {unit:?}"
        );
    }
    assert!(unit.last().unwrap() > &(1.3 * unit[2]));
    for (u, e) in unit.iter().zip(&edges) {
        assert!(
            e <= &(u + 1e-12),
            "edges-only is an underestimate: {e} > {u}"
        );
    }
    let peak = edges.iter().cloned().fold(0.0, f64::max);
    assert!(
        *edges.last().unwrap() < 0.9 * peak,
        "edges-only must fall for large φ: {edges:?}"
    );
    assert!(unit.last().unwrap() > &(1.2 * edges.last().unwrap()));
}

/// Meyer's thin parallelepiped (1 × ε × ε, ℓ = 1): no seven-finger frictionless grasp has a
/// nasty measure above 5√2·ε.
#[test]
fn meyer_thin_parallelepiped_nasty_bound() {
    let eps = 0.05;
    let h = [0.5, eps / 2.0, eps / 2.0];
    // The box's boundary: each face's corners with the face's inward normal.
    let mut bpts = Vec::new();
    for face in 0..6 {
        let axis = face / 2;
        let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
        let others: Vec<usize> = (0..3).filter(|&k| k != axis).collect();
        for (s1, s2) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let mut p = [0.0; 3];
            p[axis] = sign * h[axis];
            p[others[0]] = s1 * h[others[0]];
            p[others[1]] = s2 * h[others[1]];
            let mut n = Vector3::zeros();
            n[axis] = -sign;
            bpts.push((Point3::from(p), n));
        }
    }
    let frame = BodyFrame::default();
    let boundary = boundary_wrenches(Space::Spatial, &bpts, 0, 1, &frame);
    let opts = MeasureOptions {
        boundary: Some(vec![boundary]),
        ..MeasureOptions::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1990);
    let mut in_closure = 0;
    let mut best: f64 = 0.0;
    for _ in 0..150 {
        let cs: Vec<Contact> = (0..7)
            .map(|i| {
                let face = if i < 6 { i } else { rng.random_range(0..6) };
                let (p, n) = box_point(&mut rng, h, face);
                contact(p, n, 0.0)
            })
            .collect();
        let sys = system(Space::Spatial, &cs, frame, FrictionOptions::default());
        let r = measure(MeasureKind::Nasty, &sys, &opts).unwrap();
        if r.closure {
            in_closure += 1;
        }
        best = best.max(r.bounds.value);
        assert!(
            r.bounds.value <= 5.0 * 2f64.sqrt() * eps + 1e-12,
            "{:?}",
            r.bounds
        );
    }
    assert!(
        in_closure > 5,
        "the test must see closure grasps ({in_closure})"
    );
    assert!(best > 0.0);
}

/// Table 1.1: seven well-placed frictionless contacts on the cube [−1, 1]³ are in closure
/// and no six of them are. The engine's closure decision (and its separating direction, a
/// certificate) agrees with the LP closure test; with seven the measures match the hull.
#[test]
fn cube_seven_frictionless_contacts_and_every_six_fail() {
    let cs: Vec<Contact> = [
        ([-1.0, 0.0, -0.5], [1.0, 0.0, 0.0]),
        ([1.0, -0.75, -0.5], [-1.0, 0.0, 0.0]),
        ([0.5, -1.0, -0.25], [0.0, 1.0, 0.0]),
        ([-0.25, 1.0, 0.0], [0.0, -1.0, 0.0]),
        ([0.25, 0.0, -1.0], [0.0, 0.0, 1.0]),
        ([-0.25, 0.5, 1.0], [0.0, 0.0, -1.0]),
        ([0.75, -0.25, 1.0], [0.0, 0.0, -1.0]),
    ]
    .iter()
    .map(|&(p, n)| contact(p, n, 0.0))
    .collect();
    let f = FrictionOptions::default();
    let sys = system(Space::Spatial, &cs, BodyFrame::default(), f);
    let lp = |s: &WrenchSystem| {
        clampwise::wrench::closure::closure(s, &ClosureOptions::default())
            .unwrap()
            .in_closure
    };
    assert!(lp(&sys));
    for model in [ForceModel::Sum, ForceModel::Max] {
        let r = largest_scale(&sys, &model, &Target::Ball, &Tolerance::default()).unwrap();
        assert!(r.closure && r.confirmed && r.bounds.exact, "{r:?}");
        let pts = if model == ForceModel::Sum {
            let mut p = points_of(&sys);
            p.push(DVector::zeros(6));
            p
        } else {
            minkowski_points(&sys.contacts)
        };
        let e = ConvexHull::new(&pts).unwrap().min_offset();
        assert!(rel_close(r.bounds.value, e, 1e-9), "{:?} vs {e}", r.bounds);
    }
    for skip in 0..7 {
        let six: Vec<Contact> = (0..7)
            .filter(|&i| i != skip)
            .map(|i| cs[i].clone())
            .collect();
        let s6 = system(Space::Spatial, &six, BodyFrame::default(), f);
        assert!(!lp(&s6), "without contact {skip}");
        for model in [ForceModel::Sum, ForceModel::Max] {
            let r = largest_scale(&s6, &model, &Target::Ball, &Tolerance::default()).unwrap();
            assert!(!r.closure && r.bounds.value == 0.0, "without {skip}: {r:?}");
            let a = r.separating.unwrap();
            assert!((a.norm() - 1.0).abs() < 1e-9);
            for w in s6.all_wrenches() {
                assert!(a.dot(w) <= 1e-9, "without {skip}: a·w = {}", a.dot(w));
            }
        }
    }
}

/// §2.1.1: r_con ≤ r_hyb ≤ r_max ≤ n·r_con.
#[test]
fn force_model_inequalities() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut checked = 0;
    for _ in 0..30 {
        let n = rng.random_range(3..7);
        let cs = random_box_grasp(&mut rng, n, 0.4);
        let sys = system(
            Space::Spatial,
            &cs,
            BodyFrame::default(),
            FrictionOptions {
                cone_points: 5,
                approx: ConeApprox::UnitForces,
            },
        );
        let con = ball(&sys, &ForceModel::Sum);
        let groups = ForceModel::Groups(vec![(0..n / 2).collect(), (n / 2..n).collect()]);
        let hyb = ball(&sys, &groups);
        let max = ball(&sys, &ForceModel::Max);
        assert!(
            con <= hyb + 1e-12 && hyb <= max + 1e-12,
            "{con} {hyb} {max}"
        );
        assert!(max <= n as f64 * con + 1e-12);
        if con > 0.0 {
            checked += 1;
        }
    }
    assert!(checked > 10);
}

// ---------------------------------------------------------------------------------------
// Cross-checks against the slow twins

#[test]
fn sum_ball_equals_facet_enumeration_on_random_grasps() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut closure = 0;
    let mut total = 0;
    for round in 0..240 {
        let planar = round % 2 == 0;
        let mu = [0.0, 0.3, 0.8][round % 3];
        let (sys, n) = if planar {
            let n = rng.random_range(3..8);
            let cs = random_square_grasp(&mut rng, n, mu);
            let f = FrictionOptions {
                cone_points: rng.random_range(2..6),
                approx: ConeApprox::UnitForces,
            };
            (system(Space::Planar, &cs, BodyFrame::default(), f), n)
        } else {
            let n = rng.random_range(3..8);
            let cs = random_box_grasp(&mut rng, n, mu);
            let f = FrictionOptions {
                cone_points: rng.random_range(3..7),
                approx: ConeApprox::UnitForces,
            };
            (system(Space::Spatial, &cs, BodyFrame::default(), f), n)
        };
        let _ = n;
        let pts = points_of(&sys);
        let e = ball_by_enumeration(&pts).unwrap_or(0.0);
        let r =
            largest_scale(&sys, &ForceModel::Sum, &Target::Ball, &Tolerance::default()).unwrap();
        assert!(
            rel_close(r.bounds.value, e, 1e-9) || (e < 1e-9 && r.bounds.value < 1e-9),
            "round {round}: engine {:?} vs hull {e}",
            r.bounds
        );
        if e > 1e-9 {
            assert!(
                r.closure && r.bounds.exact && r.confirmed,
                "round {round}: {r:?}"
            );
            closure += 1;
        }
        total += 1;
    }
    assert!(closure > total / 3, "{closure} of {total} in closure");
}

#[test]
fn max_ball_equals_minkowski_sum_enumeration() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let mut closure = 0;
    for round in 0..200 {
        let planar = round % 2 == 0;
        let mu = if round % 3 == 0 { 0.0 } else { 0.5 };
        let sys = if planar {
            let n = if mu > 0.0 {
                rng.random_range(2..5)
            } else {
                rng.random_range(3..7)
            };
            let cs = random_square_grasp(&mut rng, n, mu);
            system(
                Space::Planar,
                &cs,
                BodyFrame::default(),
                FrictionOptions {
                    cone_points: 3,
                    approx: ConeApprox::UnitForces,
                },
            )
        } else {
            let n = if mu > 0.0 { 3 } else { rng.random_range(6..8) };
            let cs = random_box_grasp(&mut rng, n, mu);
            system(
                Space::Spatial,
                &cs,
                BodyFrame::default(),
                FrictionOptions {
                    cone_points: 3,
                    approx: ConeApprox::UnitForces,
                },
            )
        };
        let mink = minkowski_points(&sys.contacts);
        let e = match ConvexHull::new(&mink) {
            Ok(h) if h.contains_origin_interior() => h.min_offset(),
            _ => 0.0,
        };
        let v = ball(&sys, &ForceModel::Max);
        assert!(
            rel_close(v, e, 1e-9) || (e < 1e-9 && v < 1e-9),
            "round {round}: engine {v} vs enumeration {e}"
        );
        if e > 1e-9 {
            closure += 1;
        }
    }
    assert!(closure > 50, "{closure}");
}

#[test]
fn polytope_targets_match_enumeration_and_lp() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..20 {
        let cs = random_box_grasp(&mut rng, 4, 0.5);
        let sys = system(
            Space::Spatial,
            &cs,
            BodyFrame::default(),
            FrictionOptions::default(),
        );
        let pts = points_of(&sys);
        let loads: Vec<DVector<f64>> = (0..3)
            .map(|_| DVector::from_fn(6, |_, _| rng.random_range(-1.0..1.0)))
            .collect();
        for target in [
            clampwise::measure::polytope::axes_target(6),
            clampwise::measure::polytope::task_target(&loads, 6).unwrap(),
            Target::BallPerBody { block: 3 },
        ] {
            let r = largest_scale_points(&pts, &target, &Tolerance::default());
            let e = scale_by_enumeration(&pts, &target).unwrap();
            assert!(rel_close(r.bounds.value, e, 1e-9), "{:?} vs {e}", r.bounds);
            if let (true, Target::Polytope(vs)) = (r.closure, &target) {
                let lp = scale_by_lp(&SupportSet::hull(&pts), vs).unwrap();
                assert!(
                    rel_close(r.bounds.value, lp, 1e-6),
                    "{:?} vs LP {lp}",
                    r.bounds
                );
            }
        }
    }
}

#[test]
fn early_stop_reports_cover_or_confirmed_bad_facet() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let pts: Vec<DVector<f64>> = (0..60)
        .map(|_| {
            let v = DVector::from_fn(6, |_, _| rng.random_range(-1.0..1.0));
            v.normalize()
        })
        .collect();
    let exact = largest_scale_points(&pts, &Target::Ball, &Tolerance::default());
    let rho = exact.bounds.value;
    let hi = largest_scale_points_until(&pts, &Target::Ball, &Tolerance::default(), rho * 0.5);
    assert!(hi.reached_threshold && hi.bounds.lower >= rho * 0.5);
    assert!(hi.bounds.iterations <= exact.bounds.iterations);
    let lo = largest_scale_points_until(&pts, &Target::Ball, &Tolerance::default(), rho * 1.5);
    assert!(!lo.reached_threshold && lo.bounds.upper < rho * 1.5);
    assert!(lo.bounds.lower <= rho * (1.0 + 1e-9) && lo.bounds.upper >= rho * (1.0 - 1e-9));
    if lo.below_threshold {
        // Proven below ρ₀ by a supporting halfspace: no point beyond it, ρ₀·L crosses it.
        assert!(lo.bounds.iterations <= exact.bounds.iterations);
        let a = lo.best_query.unwrap();
        let h = pts
            .iter()
            .map(|p| a.dot(p))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(h / a.norm() < rho * 1.5);
        return;
    }
    assert!(lo.confirmed);
    let f = lo.facet.unwrap();
    assert!(f.offset < rho * 1.5 && f.support_points.len() >= 6);
    // A true facet: no point beyond it, its support points on it.
    for p in &pts {
        assert!(f.normal.dot(p) <= f.offset + 1e-9);
    }
    for &i in &f.support_points {
        assert!((f.normal.dot(&pts[i]) - f.offset).abs() < 1e-9);
    }
}

#[test]
fn assemblies_give_certified_bounds_with_a_tolerance() {
    // Two boxes side by side, fixture contacts on each and one contact between them.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut cs = Vec::new();
    for body in 0..2 {
        for c in random_box_grasp(&mut rng, 5, 0.5) {
            cs.push(Contact { body, ..c });
        }
    }
    cs.push(Contact {
        reaction_body: Some(1),
        ..contact([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 0.5)
    });
    let frames = [BodyFrame::default(); 2];
    let sys = WrenchSystem::new(
        Space::Spatial,
        &cs,
        &frames,
        &FrictionOptions {
            cone_points: 4,
            approx: ConeApprox::UnitForces,
        },
    )
    .unwrap();
    assert_eq!(sys.dim, 12);
    let loose = largest_scale(
        &sys,
        &ForceModel::Sum,
        &Target::Ball,
        &Tolerance::with_rel_gap(1e-2),
    )
    .unwrap();
    let exact =
        largest_scale(&sys, &ForceModel::Sum, &Target::Ball, &Tolerance::default()).unwrap();
    assert!(loose.closure && exact.closure);
    assert!(exact.bounds.exact);
    assert!(loose.bounds.lower <= exact.bounds.value + 1e-12);
    assert!(loose.bounds.upper >= exact.bounds.value - 1e-12);
    assert!(loose.bounds.rel_gap() <= 1e-2 + 1e-12);
    // The exact run agrees with the LP twin for the axes target (facet enumeration in
    // ℝ¹² is too slow for a test).
    let axes = clampwise::measure::polytope::axes_target(12);
    let ea = largest_scale(&sys, &ForceModel::Sum, &axes, &Tolerance::default()).unwrap();
    let Target::Polytope(vs) = &axes else {
        unreachable!()
    };
    let lp = scale_by_lp(
        &SupportSet::from_system(&sys, &ForceModel::Sum).unwrap(),
        vs,
    )
    .unwrap();
    assert!(
        rel_close(ea.bounds.value, lp, 1e-6),
        "{:?} vs LP {lp}",
        ea.bounds
    );
    // ball-k ≤ ball for k = 2 (the direct sum of balls contains the ball).
    let bk = largest_scale(
        &sys,
        &ForceModel::Sum,
        &Target::BallPerBody { block: 6 },
        &Tolerance::default(),
    )
    .unwrap();
    assert!(bk.bounds.value <= exact.bounds.value + 1e-12);
    assert!(bk.bounds.value >= exact.bounds.value / 2f64.sqrt() - 1e-12);
}

fn random_planar_closure(rng: &mut ChaCha8Rng) -> WrenchSystem {
    loop {
        let cs = random_square_grasp(rng, 4, 0.3);
        let sys = system(
            Space::Planar,
            &cs,
            BodyFrame::default(),
            FrictionOptions::default(),
        );
        if ball(&sys, &ForceModel::Sum) > 0.02 {
            return sys;
        }
    }
}

fn random_spatial_closure(rng: &mut ChaCha8Rng, n: usize) -> WrenchSystem {
    loop {
        let cs = random_box_grasp(rng, n, 0.5);
        let sys = system(
            Space::Spatial,
            &cs,
            BodyFrame::default(),
            FrictionOptions {
                cone_points: 4,
                approx: ConeApprox::UnitForces,
            },
        );
        if ball(&sys, &ForceModel::Sum) > 0.02 {
            return sys;
        }
    }
}

#[test]
fn ellipsoid_socp_equals_search_and_all_facet_socp() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for planar in [true, false] {
        for _ in 0..2 {
            let (sys, space, comps) = if planar {
                (random_planar_closure(&mut rng), Space::Planar, 2)
            } else {
                (random_spatial_closure(&mut rng, 4), Space::Spatial, 3)
            };
            let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
            let r = ellipsoid_measure(&set, space, 1, &Tolerance::default()).unwrap();
            assert!(r.closure);
            assert_eq!(r.reference_offset[0].len(), comps);
            let search = ellipsoid_search(&set, space, 1, 3.0);
            let s = search.lower;
            // Both values are attained (each is the exact ball measure at its reference
            // point); the SOCP stops at ELLIPSOID_REL_GAP = 1e-8, the search (a
            // subgradient ellipsoid method, certified) at 1e-11, so they agree to 1e-8.
            assert!(
                rel_close(r.bounds.value, s, 1e-7),
                "{:?} vs search {search:?}",
                r.bounds
            );
            // Each bracket holds the other's attained value.
            assert!(
                r.bounds.value <= search.upper * (1.0 + 1e-10),
                "{:?} vs search {search:?}",
                r.bounds
            );
            assert!(
                s <= r.bounds.upper * (1.0 + 1e-9),
                "{:?} vs search {search:?}",
                r.bounds
            );
            assert!(
                search.upper - search.lower <= 1e-9 * search.upper,
                "{search:?}"
            );
            // The search's optimum lies inside its ball (so its bracket is global).
            let norm: f64 = search
                .reference_offset
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt();
            assert!(norm < 2.5, "{search:?}");
            assert!(r.bounds.value >= ball(&sys, &ForceModel::Sum) - 1e-12);
            // All facets from the hull twin, one SOCP.
            let mut pts = points_of(&sys);
            pts.push(DVector::zeros(sys.dim));
            let h = ConvexHull::new(&pts).unwrap();
            let cuts: Vec<(Vec<f64>, f64)> = h
                .facets
                .iter()
                .map(|f| (f.normal.as_slice().to_vec(), f.offset))
                .collect();
            let (all, c) = solve_socp(&cuts, space, 1).unwrap();
            assert!(
                rel_close(r.bounds.value, all, 1e-6),
                "{:?} vs all-facet SOCP {all}",
                r.bounds
            );
            let at = ball_at(&set, space, &c, &Tolerance::default());
            assert!(rel_close(at, all, 1e-6));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Invariances

fn all_measures(sys: &WrenchSystem, boundary: &[DVector<f64>], loads: &[DVector<f64>]) -> Vec<f64> {
    let mut out = Vec::new();
    for kind in [
        MeasureKind::Ball,
        MeasureKind::BallK,
        MeasureKind::Axes,
        MeasureKind::Nasty,
        MeasureKind::Task,
        MeasureKind::Ellipsoid,
    ] {
        for model in [ForceModel::Sum, ForceModel::Max] {
            if kind == MeasureKind::Ellipsoid && model == ForceModel::Max {
                continue;
            }
            let opts = MeasureOptions {
                model: Some(model),
                boundary: Some(vec![boundary.to_vec()]),
                loads: Some(loads.to_vec()),
                ..MeasureOptions::default()
            };
            out.push(measure(kind, sys, &opts).unwrap().bounds.value);
        }
    }
    out
}

fn box_boundary(
    frame: &BodyFrame,
    h: [f64; 3],
    rot: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> Vec<DVector<f64>> {
    let mut bpts = Vec::new();
    for face in 0..6 {
        let axis = face / 2;
        let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
        let others: Vec<usize> = (0..3).filter(|&k| k != axis).collect();
        for (s1, s2) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let mut p = Vector3::zeros();
            p[axis] = sign * h[axis];
            p[others[0]] = s1 * h[others[0]];
            p[others[1]] = s2 * h[others[1]];
            let mut n = Vector3::zeros();
            n[axis] = -sign;
            bpts.push((Point3::from(rot * p + t), rot * n));
        }
    }
    boundary_wrenches(Space::Spatial, &bpts, 0, 1, frame)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]

    #[test]
    fn every_measure_is_invariant_under_permuting_contacts(seed in 0u64..1000) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sys = random_spatial_closure(&mut rng, 4);
        let frame = BodyFrame::default();
        let boundary = box_boundary(&frame, [1.0, 0.7, 0.5], &Rotation3::identity(), &Vector3::zeros());
        let loads = vec![DVector::from_vec(vec![0.0, 0.0, -1.0, 0.1, 0.0, 0.0])];
        let a = all_measures(&sys, &boundary, &loads);
        let mut perm = sys.clone();
        perm.contacts.shuffle(&mut rng);
        for c in perm.contacts.iter_mut() {
            c.shuffle(&mut rng);
        }
        let b = all_measures(&perm, &boundary, &loads);
        for (x, y) in a.iter().zip(&b) {
            prop_assert!(rel_close(*x, *y, 1e-7), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn ellipsoid_is_invariant_under_rigid_motions_and_ball_is_not(
        seed in 0u64..1000,
        axis in (-1.0f64..1.0, -1.0f64..1.0, 0.1f64..1.0),
        angle in -3.0f64..3.0,
        shift in (-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // Frictionless: the spatial friction rays follow a fixed world-axis rule (see
        // wrench::tangent_basis), so a rotated cone is discretized differently; without
        // friction the wrench set moves exactly with the part.
        let cs = loop {
            let cs = random_box_grasp(&mut rng, 8, 0.0);
            let s = system(Space::Spatial, &cs, BodyFrame::default(), FrictionOptions::default());
            if ball(&s, &ForceModel::Sum) > 0.01 { break cs; }
        };
        let rot = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::new(axis.0, axis.1, axis.2)), angle);
        let t = Vector3::new(shift.0, shift.1, shift.2);
        let moved: Vec<Contact> = cs.iter().map(|c| Contact { point: Point3::from(rot * c.point.coords + t), normal: rot * c.normal, ..*c }).collect();
        let f = FrictionOptions::default();
        // The torque reference stays at the origin of space while the part moves.
        let s0 = system(Space::Spatial, &cs, BodyFrame::default(), f);
        let s1 = system(Space::Spatial, &moved, BodyFrame::default(), f);
        let r0 = measure(MeasureKind::Ellipsoid, &s0, &MeasureOptions::default()).unwrap();
        let r1 = measure(MeasureKind::Ellipsoid, &s1, &MeasureOptions::default()).unwrap();
        let (e0, e1) = (r0.bounds.value, r1.bounds.value);
        prop_assert!(rel_close(e0, e1, 1e-6), "{:?} {:?} vs {:?} {:?}", r0.bounds, r0.reference_offset, r1.bounds, r1.reference_offset);
        // Ball with a fixed reference moving far away falls toward 0 (§2.3.7).
        let b0 = ball(&s0, &ForceModel::Sum);
        let far = |d: f64| {
            let fr = BodyFrame { torque_reference: Point3::new(d, 0.6 * d, -0.3 * d), characteristic_length: 1.0 };
            ball(&system(Space::Spatial, &cs, fr, f), &ForceModel::Sum)
        };
        let (b10, b100, b1000) = (far(10.0), far(100.0), far(1000.0));
        prop_assert!(b1000 < b100 && b100 < b10, "{b10} {b100} {b1000}");
        prop_assert!(b1000 < 0.01 * b0 && b1000 < 0.01 * e0);
        prop_assert!(e0 >= b0 - 1e-12);
    }

    #[test]
    fn measures_do_not_depend_on_the_length_unit(seed in 0u64..1000, unit in prop::sample::select(vec![0.001, 0.0254, 1000.0])) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cs = random_box_grasp(&mut rng, 5, 0.5);
        let h: [f64; 3] = [1.0, 0.7, 0.5];
        let ell = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        let f = FrictionOptions { cone_points: 4, approx: ConeApprox::UnitForces };
        let m = Point3::new(0.1, -0.05, 0.02);
        let fr = BodyFrame { torque_reference: m, characteristic_length: ell };
        let fr_s = BodyFrame { torque_reference: m * unit, characteristic_length: ell * unit };
        let scaled: Vec<Contact> = cs.iter().map(|c| Contact { point: c.point * unit, ..*c }).collect();
        let s0 = system(Space::Spatial, &cs, fr, f);
        let s1 = system(Space::Spatial, &scaled, fr_s, f);
        let hs = [h[0] * unit, h[1] * unit, h[2] * unit];
        let b0 = box_boundary(&fr, h, &Rotation3::identity(), &Vector3::zeros());
        let b1 = box_boundary(&fr_s, hs, &Rotation3::identity(), &Vector3::zeros());
        let loads = vec![DVector::from_vec(vec![0.0, 0.0, -1.0, 0.0, 0.0, 0.0])];
        let a = all_measures(&s0, &b0, &loads);
        let b = all_measures(&s1, &b1, &loads);
        for (x, y) in a.iter().zip(&b) {
            prop_assert!(rel_close(*x, *y, 1e-6), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn nasty_does_not_depend_on_torque_reference_or_length(
        seed in 0u64..1000,
        m in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        ell in 0.1f64..5.0,
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cs = random_box_grasp(&mut rng, 7, 0.0);
        let h = [1.0, 0.7, 0.5];
        let f = FrictionOptions::default();
        let fr0 = BodyFrame::default();
        let fr1 = BodyFrame { torque_reference: Point3::new(m.0, m.1, m.2), characteristic_length: ell };
        let val = |fr: BodyFrame| {
            let sys = system(Space::Spatial, &cs, fr, f);
            let b = box_boundary(&fr, h, &Rotation3::identity(), &Vector3::zeros());
            let opts = MeasureOptions { boundary: Some(vec![b]), ..MeasureOptions::default() };
            let sum = measure(MeasureKind::Nasty, &sys, &opts).unwrap().bounds.value;
            let opts = MeasureOptions { model: Some(ForceModel::Max), ..opts };
            (sum, measure(MeasureKind::Nasty, &sys, &opts).unwrap().bounds.value)
        };
        let (a, am) = val(fr0);
        let (b, bm) = val(fr1);
        prop_assert!(rel_close(a, b, 1e-8) && rel_close(am, bm, 1e-8), "{a} {b} {am} {bm}");
    }
}

// ---------------------------------------------------------------------------------------
// The command line

const SQUARE_GRASP: &str = r#"{"format":"clampwise.grasp/1","space":"planar","contacts":[
 {"point":[-2,-1],"normal":[1,0],"model":"coulomb","mu":1.0},
 {"point":[0,-2],"normal":[0,1],"model":"frictionless"},
 {"point":[2,1],"normal":[-1,0],"model":"coulomb","mu":1.0},
 {"point":[0,2],"normal":[0,-1],"model":"frictionless"}],
 "torque_reference":[0,0],"characteristic_length":1.0,
 "boundary":[{"point":[-2,-2],"normal":[1,0]},{"point":[-2,2],"normal":[1,0]},
   {"point":[2,-2],"normal":[-1,0]},{"point":[2,2],"normal":[-1,0]},
   {"point":[-2,-2],"normal":[0,1]},{"point":[2,-2],"normal":[0,1]},
   {"point":[-2,2],"normal":[0,-1]},{"point":[2,2],"normal":[0,-1]}],
 "loads":[[0,-1,0]]}"#;

fn json_of(o: &std::process::Output) -> serde_json::Value {
    serde_json::from_str(&stdout(o)).unwrap_or_else(|e| panic!("{e}: {}", stdout(o)))
}

#[test]
fn cli_measure_json_has_the_contract_fields() {
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("square.json");
    std::fs::write(&g, SQUARE_GRASP).unwrap();
    let gs = g.to_str().unwrap();
    let o = clampwise(&["measure", gs, "--json"], None);
    assert!(o.status.success(), "{}", crate::common::stderr(&o));
    let v = json_of(&o);
    for k in [
        "measure",
        "force_model",
        "value",
        "lower",
        "upper",
        "exact",
        "closure",
        "torque_reference",
        "characteristic_length",
        "loss_factor",
        "cone_points",
        "iterations",
        "method",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    assert_eq!(v["measure"], "ball");
    assert_eq!(v["closure"], true);
    assert_eq!(v["exact"], true);
    let expected = ball(
        &fig21(1.0f64.atan(), ConeApprox::UnitForces),
        &ForceModel::Sum,
    );
    // Same grasp with the document's default cone points (8), so compare loosely.
    assert!(v["value"].as_f64().unwrap() > 0.0 && v["value"].as_f64().unwrap() <= expected + 1e-9);
    for m in ["ball-k", "nasty", "task", "axes", "ellipsoid"] {
        let o = clampwise(&["measure", gs, "--measure", m, "--json"], None);
        assert!(o.status.success(), "{m}: {}", crate::common::stderr(&o));
        let v = json_of(&o);
        assert_eq!(v["measure"], m);
        assert!(v["value"].as_f64().unwrap() > 0.0, "{m}: {v}");
        if m == "ellipsoid" {
            assert_eq!(v["reference_point"].as_array().unwrap().len(), 2);
        }
    }
    let o = clampwise(&["measure", gs, "--force-model", "max", "--json"], None);
    let vm = json_of(&o);
    assert_eq!(vm["force_model"], "max");
    assert!(vm["value"].as_f64().unwrap() >= v["value"].as_f64().unwrap());
    // Human output.
    let o = clampwise(&["measure", gs], None);
    assert!(o.status.success());
    assert!(stdout(&o).contains("force closure: yes"));
}

#[test]
fn cli_not_in_closure_is_a_measurement() {
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("open.json");
    std::fs::write(
        &g,
        r#"{"space":"planar","contacts":[{"point":[0,-1],"normal":[0,1],"model":"frictionless"},
            {"point":[0,1],"normal":[0,-1],"model":"frictionless"}]}"#,
    )
    .unwrap();
    let o = clampwise(&["measure", g.to_str().unwrap(), "--json"], None);
    assert_eq!(o.status.code(), Some(0));
    let v = json_of(&o);
    assert_eq!(v["closure"], false);
    assert_eq!(v["value"], 0.0);
    assert!(v["separating_direction"].is_array());
}

#[test]
fn cli_batch_keeps_order_and_reports_bad_lines() {
    let dir = tempfile::tempdir().unwrap();
    let b = dir.path().join("many.jsonl");
    let one = SQUARE_GRASP.replace('\n', " ");
    let text = format!(
        "{one}\n{{\"space\":\"planar\",\"contacts\":[]}}\nnot json\n{}\n",
        one.replace("\"mu\":1.0", "\"mu\":0.6")
    );
    std::fs::write(&b, text).unwrap();
    let o = clampwise(&["measure", "--batch", b.to_str().unwrap()], None);
    // Bad lines make the run exit 2, as in `closure --batch`; each is reported on stderr.
    assert_eq!(o.status.code(), Some(2), "{}", crate::common::stderr(&o));
    let err = crate::common::stderr(&o);
    assert!(err.contains("many.jsonl:2:"), "{err}");
    assert!(err.contains("many.jsonl:3:"), "{err}");
    assert!(err.contains("2 of 4 lines could not be evaluated"), "{err}");
    let lines: Vec<serde_json::Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    assert_eq!(lines[0]["line"], 1);
    assert!(lines[0]["value"].as_f64().unwrap() > 0.0);
    assert!(lines[1]["error"].as_str().unwrap().contains("contacts"));
    assert!(lines[2]["error"].is_string());
    assert!(lines[3]["value"].as_f64().unwrap() < lines[0]["value"].as_f64().unwrap());
}

#[test]
fn cli_bad_input_is_exit_2_with_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("bad.json");
    std::fs::write(&g, SQUARE_GRASP).unwrap();
    let o = clampwise(
        &[
            "measure",
            g.to_str().unwrap(),
            "--measure",
            "task",
            "--wrench",
            "1,2",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(crate::common::stderr(&o).contains("loads[0]"));
}

#[test]
fn cli_unknown_measure_or_force_model_names_are_usage_errors() {
    // Regression: `measure --force-model` once fell back to `sum` for any other string;
    // the names are now the library's enums, checked by the parser (exit 2, the choices).
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("square.json");
    std::fs::write(&g, SQUARE_GRASP).unwrap();
    let g = g.to_str().unwrap();
    for args in [
        vec!["measure", g, "--force-model", "summ"],
        vec!["measure", g, "--measure", "balls"],
        vec!["forces", g, "--wrench", "0,0,0", "--force-model", "summ"],
    ] {
        let o = clampwise(&args, None);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = crate::common::stderr(&o);
        assert!(err.contains("possible values"), "{args:?}: {err}");
    }
    let o = clampwise(&["measure", g, "--force-model", "max", "--json"], None);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(json_of(&o)["force_model"], "max");
}

/// Random stacked assemblies in ℝ¹⁸ and ℝ²⁴ (`stacks.rs`): the figures' bounds as
/// `measure` computes them (engine at a gap, axis rays, block sections, dual ascent) are
/// certified both ways. No exact value is affordable there, so the checks are the
/// independent ones: every sampled direction `u` gives `h_P(u)/h_L(u)` at or above the
/// lower bound, the block sections' bracket overlaps the engine's, and the combined gap is
/// no wider than the engine's and the axis rays' alone.
#[test]
fn stacked_assemblies_get_certified_figures_in_r18_and_r24() {
    use clampwise::measure::{ball::target_support, cross, sections};
    let tol = Tolerance {
        rel_gap: 1e-2,
        max_iterations: 3000,
        ..Tolerance::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    for (seed, k) in [(0u64, 3usize), (1, 3), (2, 3), (3, 4)] {
        let sys = crate::stacks::stacked_assembly(seed, k);
        let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
        for (kind, target) in [
            (MeasureKind::BallK, Target::BallPerBody { block: 6 }),
            (MeasureKind::Ball, Target::Ball),
        ] {
            let opts = MeasureOptions {
                tolerance: tol,
                ..MeasureOptions::default()
            };
            let r = measure(kind, &sys, &opts).unwrap();
            let b = &r.bounds;
            assert!(r.closure, "{seed}/{k}: {b:?}");
            assert!(b.lower > 0.0 && b.lower <= b.upper, "{seed}/{k}: {b:?}");
            let e = engine::run(&set, &target, &tol, None);
            let before = cross::tighten(
                e.bounds.clone(),
                cross::axis_ray_bounds(&set, &target).unwrap(),
            );
            let s = sections::section_bounds(&set, &target, 6).unwrap().unwrap();
            assert!(
                s.lower <= e.bounds.upper * (1.0 + 1e-9),
                "{seed}/{k}: {s:?} {e:?}"
            );
            assert!(
                e.bounds.lower <= s.upper * (1.0 + 1e-9),
                "{seed}/{k}: {s:?} {e:?}"
            );
            assert!(b.lower >= before.lower && b.upper <= before.upper * (1.0 + 1e-12));
            for _ in 0..400 {
                let u = DVector::from_fn(sys.dim, |_, _| rng.random_range(-1.0..1.0));
                let ratio = set.support_value(u.as_slice()) / target_support(&target, &u);
                assert!(
                    ratio >= b.lower * (1.0 - 1e-9),
                    "{seed}/{k}: {ratio} < {b:?}"
                );
            }
        }
    }
}

/// The ellipsoid measure of random stacked assemblies in ℝ¹⁸ as `measure` computes it
/// there (cutting planes on the block sections): every bound is checked independently.
/// The lower bound holds at the reference offsets returned (sampled directions `u` of the
/// shifted set give `h(u)/|u|` at or above it); the upper bound is at least the block
/// sections' certified ball measure at random other offsets (it bounds the maximum over
/// all of them) and at most every pure-force support.
#[test]
fn stacked_assemblies_get_a_bracketed_ellipsoid_figure_in_r18() {
    use clampwise::measure::ellipsoid::{shift_wrench, ENGINE_MAX_DIM, SECTIONS_METHOD};
    use clampwise::measure::sections;
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    for seed in [0u64, 1] {
        let sys = crate::stacks::stacked_assembly(seed, 3);
        assert!(sys.dim > ENGINE_MAX_DIM);
        let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
        let r = measure(MeasureKind::Ellipsoid, &sys, &MeasureOptions::default()).unwrap();
        let b = &r.bounds;
        assert!(r.closure, "{seed}: {b:?}");
        assert_eq!(b.method, SECTIONS_METHOD);
        assert!(
            b.lower > 0.0 && b.lower <= b.upper && b.upper.is_finite(),
            "{seed}: {b:?}"
        );
        let offsets = r.reference_offset.clone().unwrap();
        assert_eq!(offsets.len(), 3);
        let flat: Vec<f64> = offsets.concat();
        let at = set.map_points(|w| shift_wrench(Space::Spatial, w, &flat));
        for _ in 0..300 {
            let u = DVector::from_fn(sys.dim, |_, _| rng.random_range(-1.0..1.0));
            let ratio = at.support_value(u.as_slice()) / u.norm();
            assert!(ratio >= b.lower * (1.0 - 1e-9), "{seed}: {ratio} < {b:?}");
        }
        for _ in 0..2 {
            let c: Vec<f64> = (0..9).map(|_| rng.random_range(-0.5..0.5)).collect();
            let shifted = set.map_points(|w| shift_wrench(Space::Spatial, w, &c));
            if let Some(s) = sections::section_bounds(&shifted, &Target::Ball, 6).unwrap() {
                assert!(s.lower <= b.upper * (1.0 + 1e-9), "{seed}: {s:?} > {b:?}");
            }
        }
        for j in 0..3 {
            for i in 0..3 {
                let mut a = vec![0.0; sys.dim];
                a[6 * j + i] = 1.0;
                assert!(b.upper <= set.support_value(&a) * (1.0 + 1e-12), "{seed}");
            }
        }
    }
}
