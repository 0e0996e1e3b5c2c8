//! A generator of random stacked assemblies (blocks on a plate, pins on blocks) for the
//! ℝ^{6k} figures: shared by `measure::stacked_assemblies_*` and `benches/measures.rs`
//! (which includes this file by path).
//!
//! Body 0 is a plate on the table (four corner supports, two side locators, two side
//! clamps); each block sits in a pocket of the plate (four bottom contacts and one contact
//! on each side wall, all part–part) and has a down clamp; each pin stands in a hole of a
//! block (four bottom-ring contacts and four side contacts, part–part) and has a down
//! clamp. Sizes, positions and friction coefficients (0.2–0.5 per contact) are drawn from
//! the seed. Lengths in metres; torque references at the bodies' centres, characteristic
//! lengths their half diagonals.

use clampwise::wrench::{
    BodyFrame, ConeApprox, Contact, ContactModel, FrictionOptions, Space, WrenchSystem,
};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Rays per friction cone of the generated systems (the plan's default count).
pub const CONE_POINTS: usize = 4;

/// An axis-aligned box body: centre and half sizes.
struct Body {
    c: Point3<f64>,
    h: Vector3<f64>,
}

fn contact(
    rng: &mut ChaCha8Rng,
    p: Point3<f64>,
    n: Vector3<f64>,
    body: usize,
    other: Option<usize>,
) -> Contact {
    Contact {
        point: p,
        normal: n,
        body,
        reaction_body: other,
        model: ContactModel::Coulomb {
            mu: rng.random_range(0.2..0.5),
        },
    }
}

/// The `seed`-th random stack of `k ≥ 2` bodies: a plate, then blocks and pins (the
/// bodies after the plate alternate block, pin, block, …; a pin stands on the block
/// before it).
pub fn stacked_assembly(seed: u64, k: usize) -> WrenchSystem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = k.max(2);
    let mut bodies: Vec<Body> = Vec::with_capacity(k);
    let plate = Body {
        c: Point3::new(0.0, 0.0, 0.01),
        h: Vector3::new(
            rng.random_range(0.06..0.1),
            rng.random_range(0.04..0.08),
            0.01,
        ),
    };
    bodies.push(plate);
    let mut cs = Vec::new();
    // The plate: supports, locators, clamps.
    let p = &bodies[0];
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let q = Point3::new(
            p.c.x + 0.8 * sx * p.h.x,
            p.c.y + 0.8 * sy * p.h.y,
            p.c.z - p.h.z,
        );
        cs.push(contact(&mut rng, q, Vector3::z(), 0, None));
    }
    let (cx, cy, hx, hy, cz) = (p.c.x, p.c.y, p.h.x, p.h.y, p.c.z);
    for s in [-1.0, 1.0] {
        let y = cy + rng.random_range(-0.5..0.5) * hy;
        cs.push(contact(
            &mut rng,
            Point3::new(cx + s * hx, y, cz),
            Vector3::new(-s, 0.0, 0.0),
            0,
            None,
        ));
        let x = cx + rng.random_range(-0.5..0.5) * hx;
        cs.push(contact(
            &mut rng,
            Point3::new(x, cy + s * hy, cz),
            Vector3::new(0.0, -s, 0.0),
            0,
            None,
        ));
    }
    for i in 1..k {
        let pin = i % 2 == 0;
        let under = if pin { i - 1 } else { 0 };
        let base = &bodies[under];
        let top = base.c.z + base.h.z;
        let (h, depth) = if pin {
            let r = rng.random_range(0.003..0.006);
            (Vector3::new(r, r, rng.random_range(0.008..0.015)), 0.6)
        } else {
            (
                Vector3::new(
                    rng.random_range(0.012..0.025),
                    rng.random_range(0.012..0.025),
                    rng.random_range(0.008..0.015),
                ),
                0.5,
            )
        };
        // Seated `depth` of the under body's height (pocket or hole), off centre.
        let room = Vector3::new(base.h.x - h.x, base.h.y - h.y, 0.0) * 0.5;
        let c = Point3::new(
            base.c.x + rng.random_range(-1.0..1.0) * room.x.max(0.0),
            base.c.y + rng.random_range(-1.0..1.0) * room.y.max(0.0),
            top - depth * 2.0 * base.h.z + h.z,
        );
        let bottom = c.z - h.z;
        let wall = (bottom + top) * 0.5;
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let q = Point3::new(c.x + 0.8 * sx * h.x, c.y + 0.8 * sy * h.y, bottom);
            cs.push(contact(&mut rng, q, Vector3::z(), i, Some(under)));
        }
        for s in [-1.0, 1.0] {
            let dy = rng.random_range(-0.5..0.5) * h.y;
            let dx = rng.random_range(-0.5..0.5) * h.x;
            cs.push(contact(
                &mut rng,
                Point3::new(c.x + s * h.x, c.y + dy, wall),
                Vector3::new(-s, 0.0, 0.0),
                i,
                Some(under),
            ));
            cs.push(contact(
                &mut rng,
                Point3::new(c.x + dx, c.y + s * h.y, wall),
                Vector3::new(0.0, -s, 0.0),
                i,
                Some(under),
            ));
        }
        cs.push(contact(
            &mut rng,
            Point3::new(c.x, c.y, c.z + h.z),
            -Vector3::z(),
            i,
            None,
        ));
        bodies.push(Body { c, h });
    }
    let frames: Vec<BodyFrame> = bodies
        .iter()
        .map(|b| BodyFrame::new(b.c, b.h.norm()))
        .collect();
    let friction = FrictionOptions {
        cone_points: CONE_POINTS,
        approx: ConeApprox::UnitForces,
    };
    WrenchSystem::new(Space::Spatial, &cs, &frames, &friction).expect("a valid stack")
}
