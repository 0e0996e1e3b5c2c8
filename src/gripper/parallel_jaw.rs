//! The reactive parallel-jaw gripper of §5.1 and chapter 6: a simulated machine (table X/Y,
//! spindle orientation C, two jaws with light beams A1, A2, B1, B2) and Algorithm 1.
//!
//! # Conventions
//! - The part is fixed; the gripper moves as the machine moves it. The simulator works in
//!   machine units (millimetres and degrees): the part's coordinates are scaled by
//!   `mm_per_unit` once, so that a program in G21 units and the direct simulation do the
//!   same arithmetic.
//! - Pose: the gripper centre (x, y) in the part's frame, the orientation `c` (degrees,
//!   counter-clockwise from the part's +x axis) = the direction u(c) along which the jaws
//!   close; jaw A is on the +u side ("up" = towards jaw A), jaw B on the −u side; `w` is
//!   the distance between the jaw faces.
//! - Beams are line probes parallel to the jaws, across the jaw length: beam 2 (outer) at
//!   `beam_inset` in front of the jaw face, beam 1 (inner) a further `beam_spacing` D
//!   towards the centre. So D12 = 2D: the inner pair is 2D closer together than the outer
//!   pair. A beam is interrupted when the part crosses its line (strictly).
//! - Rotation direction: +1 counter-clockwise (C increasing), −1 clockwise.
//!
//! # The machine's primitives
//! [`Gripper::probe_to`] (a straight probe, G38.3: move linearly in X, Y, C towards a
//! target and stop at the first control tick where the beam status differs from the status
//! at the start), [`Gripper::close_until_change`] (the controller's "close until the beam
//! status changes"), [`Gripper::set_width`] and [`Gripper::move_to`]. The program simulator
//! drives the same primitives, so both runs take the same steps.

use super::diameter::DiameterFunction;
use super::feasibility::step_budget;
use crate::part::Polygon;
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Default distance between beams 1 and 2 on one jaw (mm): the thesis's experiment, §6.1.2.
pub const DEFAULT_BEAM_SPACING: f64 = 0.8;
/// Default distance from a jaw face to its outer beam (mm).
pub const DEFAULT_BEAM_INSET: f64 = 1.0;
/// Default jaw length (mm): the beams span it.
pub const DEFAULT_JAW_LENGTH: f64 = 80.0;
/// Combined travel of both jaws (mm), §6.1.1: the largest opening.
pub const DEFAULT_MAX_WIDTH: f64 = 87.0;
/// Range over which one emitter/detector pair measures how much its beam is broken (mm),
/// §6.1.1 ("approximately 1.5 mm"): the span available for virtual beams.
pub const VIRTUAL_BEAM_RANGE: f64 = 1.5;
/// Resolution of the A/D converter reading beam intensity (12 bits, MAX186).
pub const AD_LEVELS: f64 = 4096.0;
/// Clearance (mm) added to the part's largest width and both jaws' beam offsets when the
/// jaws open for the start ([`default_start`]).
pub const START_MARGIN: f64 = 2.0;
/// Default safety limit on control-loop iterations of Algorithm 1.
pub const DEFAULT_MAX_ITERATIONS: usize = 200_000;

/// Cosine of an angle in degrees (the function the program interpreter uses for `COS`).
pub fn cos_deg(d: f64) -> f64 {
    d.to_radians().cos()
}

/// Sine of an angle in degrees (the function the program interpreter uses for `SIN`).
pub fn sin_deg(d: f64) -> f64 {
    d.to_radians().sin()
}

/// Geometry, sensors and control settings of the parallel-jaw gripper (millimetres).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GripperConfig {
    /// D: distance between beams 1 and 2 on each jaw (mm). D12 = 2D.
    pub beam_spacing: f64,
    /// Distance from a jaw face to its outer beam (mm).
    pub beam_inset: f64,
    /// Jaw length along the jaw (mm); the beams span it.
    pub jaw_length: f64,
    /// Largest jaw opening (mm).
    pub max_width: f64,
    /// Smallest jaw opening (mm): closing stops there.
    pub min_width: f64,
    /// Use one emitter/detector pair per jaw with two intensity thresholds ("virtual
    /// beams", §5.1.2 and §6.1.1) instead of two physical beams.
    pub virtual_beams: bool,
    /// Standard deviation of the sensor noise, as a distance (mm), per reading.
    pub noise: f64,
    /// Readings averaged per control tick (§6.1.2).
    pub samples: usize,
    /// Hysteresis (mm): a clear beam becomes interrupted when the part reaches this far
    /// past its line, an interrupted one clears when the part is this far short of it.
    pub hysteresis: f64,
    /// Motion per control tick (mm) of a translation or a jaw closing.
    pub linear_step: f64,
    /// Rotation per control tick (degrees).
    pub angular_step: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Default for GripperConfig {
    fn default() -> Self {
        GripperConfig {
            beam_spacing: DEFAULT_BEAM_SPACING,
            beam_inset: DEFAULT_BEAM_INSET,
            jaw_length: DEFAULT_JAW_LENGTH,
            max_width: DEFAULT_MAX_WIDTH,
            min_width: 0.0,
            virtual_beams: false,
            noise: 0.0,
            samples: 1,
            hysteresis: 0.0,
            linear_step: DEFAULT_BEAM_SPACING / 20.0,
            angular_step: 0.05,
            seed: 0,
        }
    }
}

impl GripperConfig {
    /// Checks the settings; returns every problem as (field, message).
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut p = Vec::new();
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.beam_spacing) {
            p.push(("beam_spacing", "must be a positive number of mm".into()));
        }
        if !(self.beam_inset.is_finite() && self.beam_inset >= 0.0) {
            p.push(("beam_inset", "must be a non-negative number of mm".into()));
        }
        if !pos(self.jaw_length) {
            p.push(("jaw_length", "must be a positive number of mm".into()));
        }
        if !pos(self.max_width) {
            p.push(("max_width", "must be a positive number of mm".into()));
        }
        if !(self.min_width.is_finite() && self.min_width >= 0.0 && self.min_width < self.max_width)
        {
            p.push(("min_width", "must be ≥ 0 and below max_width".into()));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            p.push(("noise", "must be a non-negative number of mm".into()));
        }
        if self.samples == 0 {
            p.push(("samples", "must be at least 1".into()));
        }
        if !(self.hysteresis.is_finite() && self.hysteresis >= 0.0) {
            p.push(("hysteresis", "must be a non-negative number of mm".into()));
        }
        if !pos(self.linear_step) {
            p.push(("linear_step", "must be a positive number of mm".into()));
        }
        if !pos(self.angular_step) {
            p.push((
                "angular_step",
                "must be a positive number of degrees".into(),
            ));
        }
        // Bounds of formats/limits.md: the search steps by a fraction of the beam spacing,
        // so a tiny spacing or a huge jaw would run for hours.
        use crate::limits::{
            range_problem, MAX_GRIPPER_LENGTH_MM, MAX_SAMPLES, MIN_BEAM_SPACING_MM,
        };
        for (name, v, lo) in [
            ("beam_spacing", self.beam_spacing, MIN_BEAM_SPACING_MM),
            ("beam_inset", self.beam_inset, 0.0),
            ("jaw_length", self.jaw_length, 0.0),
            ("max_width", self.max_width, 0.0),
            ("noise", self.noise, 0.0),
            ("hysteresis", self.hysteresis, 0.0),
        ] {
            if v.is_finite() && v >= 0.0 {
                if let Some(m) = range_problem(v, lo, MAX_GRIPPER_LENGTH_MM) {
                    p.push((name, format!("(mm) {m}")));
                }
            }
        }
        if self.samples > MAX_SAMPLES {
            p.push((
                "samples",
                format!("is {}; at most {MAX_SAMPLES} are allowed", self.samples),
            ));
        }
        if self.virtual_beams && self.beam_spacing >= VIRTUAL_BEAM_RANGE {
            p.push((
                "beam_spacing",
                format!(
                    "virtual beams need a spacing below the sensing range {VIRTUAL_BEAM_RANGE} mm"
                ),
            ));
        }
        p
    }

    /// D12 of the thesis: the sum over both jaws of the distance between beams 1 and 2.
    pub fn d12(&self) -> f64 {
        2.0 * self.beam_spacing
    }
}

/// The gripper's configuration: centre, orientation, jaw opening (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    /// Centre x in the part frame (mm).
    pub x: f64,
    /// Centre y in the part frame (mm).
    pub y: f64,
    /// Orientation (degrees CCW from +x): the closing direction. Not wrapped.
    pub c: f64,
    /// Distance between the jaw faces (mm).
    pub w: f64,
}

/// The four beam states; `true` = interrupted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Beams {
    /// Outer beam on jaw A.
    pub a2: bool,
    /// Inner beam on jaw A.
    pub a1: bool,
    /// Inner beam on jaw B.
    pub b1: bool,
    /// Outer beam on jaw B.
    pub b2: bool,
}

impl Beams {
    /// The state of Algorithm 1's table (0–8). A physically impossible reading (an outer
    /// beam interrupted without its inner one, possible only with noise) is read with the
    /// inner beam interrupted too: the part must cross beam 1 to reach beam 2.
    pub fn state(&self) -> u8 {
        let ka = if self.a2 {
            2
        } else if self.a1 {
            1
        } else {
            0
        };
        let kb = if self.b2 {
            2
        } else if self.b1 {
            1
        } else {
            0
        };
        state_of(ka, kb)
    }
}

/// Algorithm 1's state from the number of interrupted beams on jaw A (`ka`: 0, 1 = A1,
/// 2 = A1 and A2) and on jaw B (`kb`).
pub fn state_of(ka: u8, kb: u8) -> u8 {
    match (ka, kb) {
        (0, 0) => 0,
        (1, 0) => 1,
        (0, 1) => 2,
        (1, 1) => 3,
        (2, 1) => 4,
        (1, 2) => 5,
        (2, 0) => 6,
        (0, 2) => 7,
        _ => 8,
    }
}

/// The simulated machine and gripper with a fixed part.
#[derive(Debug, Clone)]
pub struct Gripper {
    part: Vec<Vector2<f64>>,
    config: GripperConfig,
    pose: Pose,
    status: Beams,
    rng: ChaCha8Rng,
    ticks: u64,
    budget: u64,
}

/// Cuts a polygon (any, as a vertex loop) to the half-plane n·p ≤ k.
fn clip_half_plane(poly: &[Vector2<f64>], n: Vector2<f64>, k: f64) -> Vec<Vector2<f64>> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    let m = poly.len();
    for i in 0..m {
        let p = poly[i];
        let q = poly[(i + 1) % m];
        let dp = n.dot(&p) - k;
        let dq = n.dot(&q) - k;
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
            let t = dp / (dp - dq);
            out.push(p + (q - p) * t);
        }
    }
    out
}

impl Gripper {
    /// A gripper around `part` (coordinates scaled by `mm_per_unit` into mm), starting at
    /// `start`, with its beams read once.
    pub fn new(part: &Polygon, mm_per_unit: f64, config: GripperConfig, start: Pose) -> Self {
        Self::placed(part, mm_per_unit, Vector2::zeros(), config, start)
    }

    /// A gripper around `part` lying with its origin at `offset` (mm, work coordinates;
    /// axes parallel to the work axes): poses are then in work coordinates. The program
    /// simulator and the direct run of a program with a pick site both use this, so that
    /// they do the same arithmetic.
    pub fn placed(
        part: &Polygon,
        mm_per_unit: f64,
        offset: Vector2<f64>,
        config: GripperConfig,
        start: Pose,
    ) -> Self {
        let pts: Vec<Vector2<f64>> = part
            .vertices()
            .iter()
            .map(|v| v * mm_per_unit + offset)
            .collect();
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        let budget = step_budget(&pts, &config);
        let mut g = Gripper {
            part: pts,
            config,
            pose: start,
            status: Beams::default(),
            rng,
            ticks: 0,
            budget,
        };
        g.status = g.read(Beams::default());
        g
    }

    /// The part's vertices in mm.
    pub fn part_mm(&self) -> &[Vector2<f64>] {
        &self.part
    }

    /// The settings.
    pub fn config(&self) -> &GripperConfig {
        &self.config
    }

    /// The current pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The latched beam status (from the last control tick).
    pub fn status(&self) -> Beams {
        self.status
    }

    /// Control ticks (beam readings) so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The step budget: control ticks this simulation may take (by default
    /// [`step_budget`] of the part and the settings). Past it every motion stops at once.
    pub fn step_budget(&self) -> u64 {
        self.budget
    }

    /// Replaces the step budget.
    pub fn set_step_budget(&mut self, ticks: u64) {
        self.budget = ticks;
    }

    /// True when the simulation has taken more control ticks than its step budget.
    pub fn over_budget(&self) -> bool {
        self.ticks > self.budget
    }

    /// Extent of the part along u from the centre, within the jaws' strip: (min, max), or
    /// `None` if no part of it is between the jaws' ends.
    fn extent(&self, pose: &Pose) -> Option<(f64, f64)> {
        let u = Vector2::new(cos_deg(pose.c), sin_deg(pose.c));
        let v = Vector2::new(-u.y, u.x);
        let c = Vector2::new(pose.x, pose.y);
        let half = 0.5 * self.config.jaw_length;
        let inside = self.part.iter().all(|p| (p - c).dot(&v).abs() <= half);
        let pts: Vec<Vector2<f64>> = if inside {
            self.part.iter().map(|p| p - c).collect()
        } else {
            let local: Vec<Vector2<f64>> = self.part.iter().map(|p| p - c).collect();
            let a = clip_half_plane(&local, v, half);
            clip_half_plane(&a, -v, half)
        };
        if pts.is_empty() {
            return None;
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &pts {
            let s = p.dot(&u);
            lo = lo.min(s);
            hi = hi.max(s);
        }
        Some((lo, hi))
    }

    /// Signed intrusion of the part across each beam line (mm, positive = interrupted), in
    /// the order A2, A1, B1, B2: for a part between the jaws, how far it reaches past the
    /// line towards the jaw.
    pub fn margins(&self, pose: &Pose) -> [f64; 4] {
        let o2 = 0.5 * pose.w - self.config.beam_inset;
        let o1 = o2 - self.config.beam_spacing;
        match self.extent(pose) {
            None => [f64::NEG_INFINITY; 4],
            // A line probe at offset o is crossed when lo < o < hi; the margin is the
            // distance to the nearer end of the part's extent (positive = interrupted).
            Some((lo, hi)) => {
                let m = |o: f64| (hi - o).min(o - lo);
                [m(o2), m(o1), m(-o1), m(-o2)]
            }
        }
    }

    fn gauss(&mut self) -> f64 {
        // Box–Muller from two uniforms in (0, 1].
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    fn averaged_noise(&mut self) -> f64 {
        if self.config.noise == 0.0 {
            return 0.0;
        }
        let k = self.config.samples;
        let mut s = 0.0;
        for _ in 0..k {
            s += self.gauss();
        }
        self.config.noise * s / k as f64
    }

    /// One control tick: read the beams at the current pose, with noise, averaging and
    /// hysteresis relative to the `previous` status.
    fn read(&mut self, previous: Beams) -> Beams {
        self.ticks += 1;
        let m = self.margins(&self.pose);
        let h = self.config.hysteresis;
        let decide = |value: f64, was: bool| if was { value > -h } else { value > h };
        if self.config.virtual_beams {
            // One emitter/detector pair per jaw, midway between the virtual beams; its
            // intensity (fraction of the beam blocked) is read through a 12-bit A/D
            // converter and compared with two thresholds.
            let r = VIRTUAL_BEAM_RANGE;
            let d = self.config.beam_spacing;
            let jaw = |outer: f64, was1: bool, was2: bool, g: &mut Self| {
                let phys = outer + 0.5 * d; // intrusion past the physical line
                let clean = if phys.is_finite() {
                    ((phys + 0.5 * r) / r).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let noisy = (clean + g.averaged_noise() / r).clamp(0.0, 1.0);
                let level = (noisy * (AD_LEVELS - 1.0)).round() / (AD_LEVELS - 1.0);
                // Back to an intrusion past the physical line, within the sensing range.
                let seen = level * r - 0.5 * r;
                (decide(seen + 0.5 * d, was1), decide(seen - 0.5 * d, was2))
            };
            let (a1, a2) = jaw(m[0], previous.a1, previous.a2, self);
            let (b1, b2) = jaw(m[3], previous.b1, previous.b2, self);
            Beams { a2, a1, b1, b2 }
        } else {
            let mut b = [false; 4];
            let was = [previous.a2, previous.a1, previous.b1, previous.b2];
            for i in 0..4 {
                let value = if m[i].is_finite() {
                    m[i] + self.averaged_noise()
                } else {
                    f64::NEG_INFINITY
                };
                b[i] = decide(value, was[i]);
            }
            Beams {
                a2: b[0],
                a1: b[1],
                b1: b[2],
                b2: b[3],
            }
        }
    }

    fn tick(&mut self) -> Beams {
        let prev = self.status;
        self.status = self.read(prev);
        self.status
    }

    /// A straight probe (G38.3) to (x, y, c): moves linearly and reads the beams every
    /// control tick — every `linear_step` of X/Y travel or `angular_step` of turn, whichever
    /// comes first: at the fractions k / s of the move (k = 1, 2, …, s = the move's length in
    /// ticks, the larger of the two), and once more at the target when s is not a whole
    /// number — and stops at the first tick whose beam status differs from the status at
    /// the start. Returns whether it stopped on a change (tripped).
    ///
    /// The ticks are counted from the start of the move, so a controller that knows only
    /// where the move started and where the machine is now reads the beams at the same
    /// poses (the LinuxCNC test's HAL component, `tests/linuxcnc/clampwise_beams.comp`).
    pub fn probe_to(&mut self, x: f64, y: f64, c: f64) -> bool {
        let start = self.pose;
        let s0 = self.status;
        let dxy = ((x - start.x).powi(2) + (y - start.y).powi(2)).sqrt();
        let dc = (c - start.c).abs();
        let s = (dxy / self.config.linear_step).max(dc / self.config.angular_step);
        let s = if s.is_finite() { s.min(1e9) } else { 0.0 };
        let whole = s.floor() as u64;
        let at = |g: &mut Self, t: f64| {
            g.pose.x = start.x + (x - start.x) * t;
            g.pose.y = start.y + (y - start.y) * t;
            g.pose.c = start.c + (c - start.c) * t;
        };
        for k in 1..=whole {
            at(self, k as f64 / s);
            if self.tick() != s0 {
                return true;
            }
            if self.over_budget() {
                return false;
            }
        }
        if (whole as f64) < s || whole == 0 {
            at(self, 1.0);
            return self.tick() != s0;
        }
        false
    }

    /// The controller's "close until the beam status changes": closes the jaws by
    /// `linear_step` per tick. Returns false when the jaws reached `min_width` with no change.
    pub fn close_until_change(&mut self) -> bool {
        let s0 = self.status;
        loop {
            let w = self.pose.w - self.config.linear_step;
            if w <= self.config.min_width {
                self.pose.w = self.config.min_width;
                return self.tick() != s0;
            }
            self.pose.w = w;
            if self.tick() != s0 {
                return true;
            }
            if self.over_budget() {
                return false;
            }
        }
    }

    /// The controller moves the jaws to opening `w` (clamped to the jaw range); the beams
    /// are read once at the end.
    pub fn set_width(&mut self, w: f64) {
        self.pose.w = w.clamp(self.config.min_width, self.config.max_width);
        self.tick();
    }

    /// Closes the jaws on the part (grip): each jaw stops at the part, the opening becomes
    /// the part's extent along u (the jaws are then no longer symmetric about the centre).
    /// Returns false when no part is between the jaws.
    pub fn grip(&mut self) -> bool {
        match self.extent(&self.pose) {
            Some((lo, hi)) if hi > lo => {
                self.pose.w = (hi - lo).max(self.config.min_width);
                self.tick();
                true
            }
            _ => {
                self.pose.w = self.config.min_width;
                self.tick();
                false
            }
        }
    }

    /// A positioning move (G0/G1) to (x, y, c); the beams are read once at the end.
    pub fn move_to(&mut self, x: f64, y: f64, c: f64) {
        self.pose.x = x;
        self.pose.y = y;
        self.pose.c = c;
        self.tick();
    }
}

/// How a run of Algorithm 1 ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// State 8 entered the second time: a grasp orientation found.
    Stopped,
    /// The jaws closed to their minimum without any beam changing: no part between them.
    NoPart,
    /// The iteration limit was reached.
    IterationLimit,
    /// The simulation took more control ticks than its step budget
    /// ([`Gripper::step_budget`]).
    StepBudget,
    /// A rotation of a full turn changed no beam: the part is as wide in every direction
    /// (round at the jaws' height), so there is no valley to stop in — every orientation
    /// holds it alike. Without this the search would turn for ever.
    Round,
}

/// One line of the transition log (§6.1.2): the pose when a new state was read.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transition {
    /// Transition number, from 1.
    pub n: usize,
    /// Gripper centre x (mm).
    pub x: f64,
    /// Gripper centre y (mm).
    pub y: f64,
    /// Orientation (degrees, unwrapped).
    pub c: f64,
    /// Jaw opening (mm).
    pub w: f64,
    /// The state read (0–8).
    pub state: u8,
}

/// Options of a run of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Initial rotation direction: +1 counter-clockwise, −1 clockwise (the thesis's).
    pub direction: f64,
    /// Longest straight probe (mm) of a translation.
    pub travel: f64,
    /// Longest rotation (degrees) of one rotate action.
    pub turn: f64,
    /// Safety limit on control-loop iterations.
    pub max_iterations: usize,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            direction: -1.0,
            travel: DEFAULT_MAX_WIDTH,
            turn: 360.0,
            max_iterations: DEFAULT_MAX_ITERATIONS,
        }
    }
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// How it ended.
    pub ending: Ending,
    /// The final pose.
    pub final_pose: Pose,
    /// The transition log.
    pub transitions: Vec<Transition>,
    /// Whether the rotation direction was reversed (first entry to state 8).
    pub reversed: bool,
    /// The rotation direction at the end.
    pub direction: f64,
    /// Times the oscillation guard forced a close.
    pub forced_closes: usize,
    /// Control-loop iterations.
    pub iterations: usize,
    /// Control ticks (beam readings).
    pub ticks: u64,
}

impl Run {
    /// True when Algorithm 1 stopped in state 8 (second entry).
    pub fn stopped(&self) -> bool {
        self.ending == Ending::Stopped
    }
}

/// Which way a translation state moves: +1 up (towards jaw A), −1 down, 0 not a translation.
pub fn translation_sense(state: u8) -> i8 {
    match state {
        1 | 4 | 6 => 1,
        2 | 5 | 7 => -1,
        _ => 0,
    }
}

/// Runs Algorithm 1 on the simulated gripper, exactly as its state table reads:
///
/// | state | A2 A1 B1 B2 | action |
/// |---|---|---|
/// | 0 | . . . . | close the gripper |
/// | 1 | . x . . | move up |
/// | 2 | . . x . | move down |
/// | 3 | . x x . | rotate in current direction |
/// | 4 | x x x . | move up (parallel to jaw before previous rotation) |
/// | 5 | . x x x | move down (parallel to jaw before previous rotation) |
/// | 6 | x x . . | move up |
/// | 7 | . . x x | move down |
/// | 8 | x x x x | first entry: reverse direction, back-up; otherwise stop |
///
/// Each action runs until the beam status changes. "Back-up" restores the configuration
/// (centre, orientation and jaw opening) saved when the previous rotation started; "up
/// parallel to the jaw before the previous rotation" translates along u of that saved
/// orientation. Oscillation guard (§5.1.2): when a translation state follows a translation
/// of the opposite sense with no closing and no rotation in between, the gripper closes
/// (state 0's action) instead.
pub fn run_algorithm1(g: &mut Gripper, opts: &RunOptions) -> Run {
    let mut dir = if opts.direction < 0.0 { -1.0 } else { 1.0 };
    let mut backup = g.pose();
    let mut prev_state: Option<u8> = None;
    let mut transitions = Vec::new();
    let mut entries8 = 0usize;
    let mut last_sense: i8 = 0;
    let mut forced = 0usize;
    let mut reversed = false;
    let mut ending = Ending::IterationLimit;
    let mut iterations = 0;
    while iterations < opts.max_iterations {
        if g.over_budget() {
            ending = Ending::StepBudget;
            break;
        }
        iterations += 1;
        let state = g.status().state();
        if prev_state != Some(state) {
            let p = g.pose();
            transitions.push(Transition {
                n: transitions.len() + 1,
                x: p.x,
                y: p.y,
                c: p.c,
                w: p.w,
                state,
            });
            prev_state = Some(state);
        }
        let sense = translation_sense(state);
        let action = if sense != 0 && last_sense == -sense {
            forced += 1;
            0
        } else {
            state
        };
        let p = g.pose();
        match action {
            0 => {
                last_sense = 0;
                let w0 = g.pose().w;
                if !g.close_until_change() || g.pose().w >= w0 {
                    ending = if g.over_budget() {
                        Ending::StepBudget
                    } else {
                        Ending::NoPart
                    };
                    break;
                }
            }
            1 | 6 | 2 | 7 => {
                last_sense = sense;
                let s = sense as f64 * opts.travel;
                if g.probe_to(p.x + s * cos_deg(p.c), p.y + s * sin_deg(p.c), p.c) {
                    return_to_trip(g);
                }
            }
            4 | 5 => {
                last_sense = sense;
                let s = sense as f64 * opts.travel;
                if g.probe_to(
                    p.x + s * cos_deg(backup.c),
                    p.y + s * sin_deg(backup.c),
                    p.c,
                ) {
                    return_to_trip(g);
                }
            }
            3 => {
                last_sense = 0;
                backup = p;
                let tripped = g.probe_to(p.x, p.y, p.c + dir * opts.turn);
                if tripped {
                    return_to_trip(g);
                }
                // A full turn that changed no beam is a round part — unless the turn was
                // cut short by the step budget.
                if !tripped && opts.turn >= 360.0 {
                    ending = if g.over_budget() {
                        Ending::StepBudget
                    } else {
                        Ending::Round
                    };
                    break;
                }
            }
            _ => {
                if entries8 == 0 {
                    entries8 = 1;
                    last_sense = 0;
                    dir = -dir;
                    reversed = true;
                    g.set_width(backup.w);
                    g.move_to(backup.x, backup.y, backup.c);
                } else {
                    ending = Ending::Stopped;
                    break;
                }
            }
        }
    }
    Run {
        ending,
        final_pose: g.pose(),
        transitions,
        reversed,
        direction: dir,
        forced_closes: forced,
        iterations,
        ticks: g.ticks(),
    }
}

/// What the program does after a probe that tripped: the machine returns to the latched
/// trip pose (`G1 X#5061 Y#5062` / `G1 C#5066`, see `formats/program.md`). The simulated
/// machine is there already; the move reads the beams once more, as the program's does.
fn return_to_trip(g: &mut Gripper) {
    let q = g.pose();
    g.move_to(q.x, q.y, q.c);
}

/// The gripper before a run: at the machine's home (centre at the part origin,
/// orientation 0, jaws fully open).
pub fn home(config: &GripperConfig) -> Pose {
    Pose {
        x: 0.0,
        y: 0.0,
        c: 0.0,
        w: config.max_width,
    }
}

/// The approach, as the program does it: move over the start pose (centre and
/// orientation), then open the jaws to the start width.
pub fn approach(g: &mut Gripper, start: Pose) {
    g.move_to(start.x, start.y, start.c);
    g.set_width(start.w);
}

/// A direct run: the gripper at [`home`], the [`approach`] to `start`, then Algorithm 1.
pub fn simulate_direct(
    part: &Polygon,
    mm_per_unit: f64,
    config: GripperConfig,
    start: Pose,
    opts: &RunOptions,
) -> Run {
    simulate_direct_placed(part, mm_per_unit, Vector2::zeros(), config, start, opts)
}

/// [`simulate_direct`] with the part's origin at `offset` (mm, work coordinates; see
/// [`Gripper::placed`]): `start` and the results are in work coordinates.
pub fn simulate_direct_placed(
    part: &Polygon,
    mm_per_unit: f64,
    offset: Vector2<f64>,
    config: GripperConfig,
    start: Pose,
    opts: &RunOptions,
) -> Run {
    let h = home(&config);
    let mut g = Gripper::placed(part, mm_per_unit, offset, config, h);
    approach(&mut g, start);
    run_algorithm1(&mut g, opts)
}

/// A sensible start for a part: the gripper centred on the part's convex hull (the middle
/// of its bounding box), jaws open to the largest diameter plus both beam offsets and a
/// margin, clamped to the jaw range.
pub fn default_start(part: &Polygon, mm_per_unit: f64, config: &GripperConfig, c: f64) -> Pose {
    let pts: Vec<Vector2<f64>> = part.vertices().iter().map(|v| v * mm_per_unit).collect();
    let (mut lo, mut hi) = (pts[0], pts[0]);
    for p in &pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let mid = (lo + hi) * 0.5;
    let dmax = DiameterFunction::new(&pts)
        .map(|d| d.local_maxima().iter().map(|m| m.value).fold(0.0, f64::max))
        .unwrap_or(0.0);
    let w = start_width(dmax, config);
    Pose {
        x: mid.x,
        y: mid.y,
        c,
        w: w.min(config.max_width),
    }
}

/// The opening the jaws need to start around a part `dmax` mm wide at its widest: the
/// width, both jaws' beam offsets and [`START_MARGIN`] (not clamped to the jaw range).
pub fn start_width(dmax: f64, config: &GripperConfig) -> f64 {
    dmax + 2.0 * (config.beam_inset + config.beam_spacing) + START_MARGIN
}

/// Writes the transition log as CSV: `transition,x_mm,y_mm,orientation_deg,width_mm,state`,
/// six decimals (the `%f` of the machine's `LOG`).
pub fn trace_csv(transitions: &[Transition]) -> String {
    let mut s = String::from("transition,x_mm,y_mm,orientation_deg,width_mm,state\n");
    for t in transitions {
        s.push_str(&format!(
            "{},{:.6},{:.6},{:.6},{:.6},{}\n",
            t.n,
            clean(t.x),
            clean(t.y),
            clean(t.c),
            clean(t.w),
            t.state
        ));
    }
    s
}

/// Avoids printing `-0.000000`.
fn clean(v: f64) -> f64 {
    if v.abs() < 5e-7 {
        0.0
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(s: f64) -> Polygon {
        let v = |x: f64, y: f64| Vector2::new(x, y);
        Polygon::new(vec![v(0., 0.), v(s, 0.), v(s, s), v(0., s)]).unwrap()
    }

    #[test]
    fn state_table_covers_the_nine_physical_readings() {
        let b = |a2, a1, b1, b2| Beams { a2, a1, b1, b2 }.state();
        assert_eq!(b(false, false, false, false), 0);
        assert_eq!(b(false, true, false, false), 1);
        assert_eq!(b(false, false, true, false), 2);
        assert_eq!(b(false, true, true, false), 3);
        assert_eq!(b(true, true, true, false), 4);
        assert_eq!(b(false, true, true, true), 5);
        assert_eq!(b(true, true, false, false), 6);
        assert_eq!(b(false, false, true, true), 7);
        assert_eq!(b(true, true, true, true), 8);
    }

    #[test]
    fn beams_of_a_centred_square() {
        let cfg = GripperConfig::default();
        let g = Gripper::new(
            &square(0.02),
            1000.0,
            cfg,
            Pose {
                x: 10.0,
                y: 10.0,
                c: 0.0,
                w: 23.0,
            },
        );
        // Part spans ±10 mm; outer beams at ±10.5, inner at ±9.7.
        assert_eq!(g.status().state(), 3);
        let m = g.margins(&g.pose());
        assert!((m[1] - 0.3).abs() < 1e-12 && (m[0] + 0.5).abs() < 1e-12);
    }

    #[test]
    fn square_grasp_stops_near_a_face() {
        let cfg = GripperConfig::default();
        let part = square(0.02);
        let start = default_start(&part, 1000.0, &cfg, 20.0);
        let mut g = Gripper::new(&part, 1000.0, cfg, start);
        let run = run_algorithm1(&mut g, &RunOptions::default());
        assert!(run.stopped(), "{:?}", run.ending);
        assert!(run.reversed);
        // The square's diameter 20(|cos| + |sin|) has its minimum 20 at 0°: valley of height
        // 1.6 mm: |θ| ≤ ~4.6°.
        let c = run.final_pose.c.rem_euclid(90.0);
        let off = c.min(90.0 - c);
        assert!(off < 5.0, "final orientation {}", run.final_pose.c);
    }

    #[test]
    fn a_round_part_ends_as_round_not_at_the_budget() {
        // A 256-gon of radius 20 mm: no beam changes over a full turn. (The commands refuse
        // it before the run — `feasibility::refusal` — but the run itself must end too.)
        let ring: Vec<Vector2<f64>> = (0..256)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 256.0;
                Vector2::new(0.02 * t.cos(), 0.02 * t.sin())
            })
            .collect();
        let part = Polygon::new(ring).unwrap();
        let cfg = GripperConfig::default();
        let start = default_start(&part, 1000.0, &cfg, 0.0);
        let mut g = Gripper::new(&part, 1000.0, cfg, start);
        let run = run_algorithm1(&mut g, &RunOptions::default());
        assert_eq!(run.ending, Ending::Round);
        assert!(run.iterations < 100, "{} iterations", run.iterations);
    }
}
