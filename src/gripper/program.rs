//! The gripper program writer: RS-274/NGC in the LinuxCNC dialect for the mill-mounted
//! parallel-jaw gripper (chapter 6), specified in `formats/program.md`.
//!
//! The program acquires the part reactively with Algorithm 1 (an O-word `while` loop
//! whose `if/elseif` branches are the state table) and then puts it into its planned pose.
//! Axes: X/Y (table), Z (spindle height), C (spindle orientation = the jaws' closing
//! direction, degrees CCW from the part's +x axis). The jaws and beams are reached through
//! the gripper controller's standard I/O only (see [`IoMap`]); probing moves `G38.3`
//! stop when the controller's "beam status changed" line (wired to the probe input) rises.
//!
//! The program does, step for step, what [`super::parallel_jaw::run_algorithm1`] does
//! after [`super::parallel_jaw::approach`], so the program simulator and the direct
//! simulation agree transition by transition.

use super::parallel_jaw::{GripperConfig, Pose, RunOptions};
use crate::error::Problem;
use crate::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Which controller line means what. Digital outputs are `M64`/`M65 P<n>` (immediate;
/// `M62`/`M63` would be synchronized with motion), digital inputs `M66 P<n>`, analog
/// output `M68 E<n>`, analog input `M66 E<n>`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct IoMap {
    /// Digital output: open the jaws to the width on analog output `width_out`.
    pub open: u32,
    /// Digital output: close the jaws on the part (grip).
    pub close: u32,
    /// Digital output: close until the beam status changes.
    pub close_until_change: u32,
    /// Digital output: follow the object (the jaws track its boundary).
    pub follow: u32,
    /// Analog output: jaw opening target (mm).
    pub width_out: u32,
    /// Digital input: beam A2 interrupted.
    pub a2: u32,
    /// Digital input: beam A1 interrupted.
    pub a1: u32,
    /// Digital input: beam B1 interrupted.
    pub b1: u32,
    /// Digital input: beam B2 interrupted.
    pub b2: u32,
    /// Digital input: the beam status changed (pulses; also wired to the probe input).
    pub changed: u32,
    /// Analog input: the jaw opening (mm).
    pub width_in: u32,
}

impl Default for IoMap {
    fn default() -> Self {
        IoMap {
            open: 0,
            close: 1,
            close_until_change: 2,
            follow: 3,
            width_out: 0,
            a2: 0,
            a1: 1,
            b1: 2,
            b2: 3,
            changed: 4,
            width_in: 0,
        }
    }
}

/// Highest I/O index accepted (LinuxCNC's motion module allows up to 64 of each kind).
pub const MAX_IO_INDEX: u32 = 63;

impl IoMap {
    /// The signal names, as used in the job's `[gripper] io` table.
    pub const NAMES: [&'static str; 11] = [
        "open",
        "close",
        "close_until_change",
        "follow",
        "width_out",
        "a2",
        "a1",
        "b1",
        "b2",
        "changed",
        "width_in",
    ];

    fn slot(&mut self, name: &str) -> Option<&mut u32> {
        Some(match name {
            "open" => &mut self.open,
            "close" => &mut self.close,
            "close_until_change" => &mut self.close_until_change,
            "follow" => &mut self.follow,
            "width_out" => &mut self.width_out,
            "a2" => &mut self.a2,
            "a1" => &mut self.a1,
            "b1" => &mut self.b1,
            "b2" => &mut self.b2,
            "changed" => &mut self.changed,
            "width_in" => &mut self.width_in,
            _ => return None,
        })
    }

    /// Applies overrides (signal name → line number); every problem is reported, with the
    /// place `gripper.io.<name>`. Also checks that no two signals of one kind share a line.
    pub fn with_overrides(&self, overrides: &BTreeMap<String, u32>) -> Result<IoMap, Vec<Problem>> {
        let mut m = self.clone();
        let mut problems = Vec::new();
        for (k, v) in overrides {
            let place = format!("gripper.io.{k}");
            match m.slot(k) {
                None => problems.push(Problem {
                    place,
                    message: format!("unknown signal; known: {}", Self::NAMES.join(", ")),
                }),
                Some(_) if *v > MAX_IO_INDEX => problems.push(Problem {
                    place,
                    message: format!("line {v} is above {MAX_IO_INDEX}"),
                }),
                Some(s) => *s = *v,
            }
        }
        let groups: [(&str, Vec<(&str, u32)>); 4] = [
            (
                "digital output",
                vec![
                    ("open", m.open),
                    ("close", m.close),
                    ("close_until_change", m.close_until_change),
                    ("follow", m.follow),
                ],
            ),
            ("analog output", vec![("width_out", m.width_out)]),
            (
                "digital input",
                vec![
                    ("a2", m.a2),
                    ("a1", m.a1),
                    ("b1", m.b1),
                    ("b2", m.b2),
                    ("changed", m.changed),
                ],
            ),
            ("analog input", vec![("width_in", m.width_in)]),
        ];
        for (kind, g) in &groups {
            for i in 0..g.len() {
                for j in (i + 1)..g.len() {
                    if g[i].1 == g[j].1 {
                        problems.push(Problem {
                            place: format!("gripper.io.{}", g[j].0),
                            message: format!("{kind} {} is also used by `{}`", g[j].1, g[i].0),
                        });
                    }
                }
            }
        }
        if problems.is_empty() {
            Ok(m)
        } else {
            Err(problems)
        }
    }
}

/// The gripper a program was written for, carried in its settings as named parameters
/// (`#<gripper_beam_spacing>` …, see `formats/program.md`): `clampwise simulate` reads it
/// and refuses flags that contradict it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GripperHeader {
    /// D, the distance between beams 1 and 2 on each jaw (mm).
    pub beam_spacing: f64,
    /// Distance from a jaw face to its outer beam (mm).
    pub beam_inset: f64,
    /// Jaw length (mm).
    pub jaw_length: f64,
    /// Largest jaw opening (mm).
    pub max_width: f64,
    /// Smallest jaw opening (mm).
    pub min_width: f64,
    /// Virtual beams (one emitter/detector pair per jaw).
    pub virtual_beams: bool,
    /// Motion per control tick of a translation or a close (mm).
    pub linear_step: f64,
    /// Rotation per control tick (degrees).
    pub angular_step: f64,
    /// Millimetres per unit of the part coordinates the program was computed from.
    pub mm_per_part_unit: f64,
}

/// Parameter names of the [`GripperHeader`], in the order written, with their comments.
pub const HEADER_PARAMETERS: [(&str, &str); 9] = [
    (
        "gripper_beam_spacing",
        "D: beam 1 to beam 2 on each jaw, mm",
    ),
    ("gripper_beam_inset", "jaw face to outer beam, mm"),
    ("gripper_jaw_length", "mm, the beams span it"),
    ("gripper_max_width", "largest jaw opening, mm"),
    ("gripper_min_width", "smallest jaw opening, mm"),
    (
        "gripper_virtual_beams",
        "1: one emitter/detector pair per jaw",
    ),
    (
        "gripper_linear_step",
        "control tick of a translation or a close, mm",
    ),
    (
        "gripper_angular_step",
        "control tick of a rotation, degrees",
    ),
    ("part_mm_per_unit", "mm per unit of the part coordinates"),
];

impl GripperHeader {
    /// The header of a program written for `config` and a part in units of `mm_per_unit` mm.
    pub fn of(config: &GripperConfig, mm_per_unit: f64) -> Self {
        GripperHeader {
            beam_spacing: config.beam_spacing,
            beam_inset: config.beam_inset,
            jaw_length: config.jaw_length,
            max_width: config.max_width,
            min_width: config.min_width,
            virtual_beams: config.virtual_beams,
            linear_step: config.linear_step,
            angular_step: config.angular_step,
            mm_per_part_unit: mm_per_unit,
        }
    }

    fn values(&self) -> [f64; 9] {
        [
            self.beam_spacing,
            self.beam_inset,
            self.jaw_length,
            self.max_width,
            self.min_width,
            if self.virtual_beams { 1.0 } else { 0.0 },
            self.linear_step,
            self.angular_step,
            self.mm_per_part_unit,
        ]
    }

    /// The header's lines of NGC (named-parameter assignments with comments).
    pub fn ngc(&self) -> String {
        let mut s = String::new();
        for ((name, what), v) in HEADER_PARAMETERS.iter().zip(self.values()) {
            let _ = writeln!(s, "#<{name}> = {}  ({what})", num(v));
        }
        s
    }

    /// Applies the header to `config` (its geometry and control ticks; noise, samples,
    /// hysteresis and seed are the simulation's, not the program's).
    pub fn apply(&self, config: &mut GripperConfig) {
        config.beam_spacing = self.beam_spacing;
        config.beam_inset = self.beam_inset;
        config.jaw_length = self.jaw_length;
        config.max_width = self.max_width;
        config.min_width = self.min_width;
        config.virtual_beams = self.virtual_beams;
        config.linear_step = self.linear_step;
        config.angular_step = self.angular_step;
    }

    /// Reads the header from a parsed program: `None` when it has none (a program written
    /// by hand or by an older clampwise); an error naming the file and line when it has
    /// part of one or a value out of range.
    pub fn read(program: &super::interp::Program) -> Result<Option<(GripperHeader, usize)>> {
        let constants = program.constants();
        let find = |name: &str| constants.iter().find(|c| c.0 == name);
        let found: Vec<Option<&(String, f64, usize)>> =
            HEADER_PARAMETERS.iter().map(|(n, _)| find(n)).collect();
        if found.iter().all(Option::is_none) {
            return Ok(None);
        }
        let missing: Vec<&str> = HEADER_PARAMETERS
            .iter()
            .zip(&found)
            .filter(|(_, f)| f.is_none())
            .map(|((n, _), _)| *n)
            .collect();
        let first_line = found.iter().flatten().map(|c| c.2).min().unwrap_or(1);
        if !missing.is_empty() {
            return Err(Error::input(
                program.file(),
                format!("line {first_line}"),
                format!(
                    "the gripper header is incomplete: #<{}> not set",
                    missing.join(">, #<")
                ),
            )
            .with_hint("set every header parameter at the top of the program, or none"));
        }
        let v: Vec<f64> = found.iter().flatten().map(|c| c.1).collect();
        let h = GripperHeader {
            beam_spacing: v[0],
            beam_inset: v[1],
            jaw_length: v[2],
            max_width: v[3],
            min_width: v[4],
            virtual_beams: v[5] != 0.0,
            linear_step: v[6],
            angular_step: v[7],
            mm_per_part_unit: v[8],
        };
        let mut cfg = GripperConfig::default();
        h.apply(&mut cfg);
        let mut bad: Vec<String> = cfg
            .problems()
            .into_iter()
            .map(|(f, m)| format!("#<gripper_{f}>: {m}"))
            .collect();
        if !(h.mm_per_part_unit.is_finite() && h.mm_per_part_unit > 0.0) {
            bad.push("#<part_mm_per_unit>: must be a positive number".into());
        }
        if !bad.is_empty() {
            return Err(Error::input(
                program.file(),
                format!("line {first_line}"),
                format!("the gripper header is invalid: {}", bad.join("; ")),
            ));
        }
        Ok(Some((h, first_line)))
    }
}

/// Where the part waits to be picked: its frame's origin in work coordinates (mm), axes
/// parallel to the work axes.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PickSite {
    /// x of the part origin (mm, work coordinates).
    pub x: f64,
    /// y of the part origin (mm, work coordinates).
    pub y: f64,
    /// Height of the part origin (mm, work Z): the jaws acquire at `z + grip_height`.
    pub z: f64,
}

/// The part's planned pose in the fixture layout (from `layout.json`), in the part's
/// length unit (metres) and degrees: the part frame's origin goes to (x, y, z) and its +x
/// axis turns by `orientation_deg` about the vertical.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlaceTarget {
    /// x (part units, work coordinates).
    pub x: f64,
    /// y (part units).
    pub y: f64,
    /// Rotation about the vertical, degrees CCW.
    pub orientation_deg: f64,
    /// Height of the part origin (part units).
    pub z: f64,
}

/// Settings of the program (machine units: mm, degrees, mm/min, deg/min, seconds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProgramSettings {
    /// The controller I/O map.
    pub io: IoMap,
    /// Height of rapid moves (mm, work Z).
    pub safe_z: f64,
    /// Height of the jaws (the beams' plane) when acquiring, above the part origin (mm).
    pub grip_height: f64,
    /// Table feed for probing translations (mm/min).
    pub feed_xy: f64,
    /// Spindle feed for probing rotations (deg/min).
    pub feed_c: f64,
    /// Z feed for lowering (mm/min).
    pub feed_z: f64,
    /// Timeout of waits on the "changed" input (s).
    pub wait_timeout: f64,
    /// Where the part is picked.
    pub pick: PickSite,
    /// File name given to `LOGOPEN`.
    pub log_file: String,
    /// Part name for the header comment.
    pub part_name: String,
    /// Further header comment lines (where the section was cut, the placement's source).
    pub notes: Vec<String>,
}

impl Default for ProgramSettings {
    fn default() -> Self {
        ProgramSettings {
            io: IoMap::default(),
            safe_z: 50.0,
            grip_height: 5.0,
            feed_xy: 300.0,
            feed_c: 720.0,
            feed_z: 200.0,
            wait_timeout: 30.0,
            pick: PickSite::default(),
            log_file: "clampwise-acquire.log".into(),
            part_name: "part".into(),
            notes: Vec::new(),
        }
    }
}

/// Formats a number for the program: six decimals when that is exact, else the shortest
/// decimal that reads back to the same `f64` (so the simulator sees exactly the values the
/// direct simulation used); never `-0` and never an exponent.
pub fn num(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = if s.parse::<f64>().ok() == Some(v) {
        s
    } else {
        format!("{v}")
    };
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0.000000".into()
    } else {
        s
    }
}

/// Dwell (s) before each reading of the beams in the acquisition loop: a controller
/// samples its inputs once per servo period (LinuxCNC's motion reads them at the start of
/// its period and reports the end of a move at its end), so a read right at the end of a
/// move may see the beams of a pose before the stop; a few periods of dwell make it see the
/// stopped pose.
pub const SETTLE_S: f64 = 0.005;

/// Meaning of the `#<done>` parameter at the end of acquisition.
pub const DONE_CODES: [(u8, &str); 5] = [
    (0, "running"),
    (1, "stopped in state 8: grasp orientation found"),
    (
        2,
        "the jaws closed without a beam changing: no part between the jaws",
    ),
    (3, "iteration limit reached"),
    (4, "a beam changed while lowering: the part is under a beam"),
];

/// Writes the program: header, approach, Algorithm 1, and (when `place` is given) the
/// placement. `start` is the gripper's start pose in the part frame (mm, degrees); `part`
/// units are converted with `mm_per_unit`.
pub fn write_program(
    config: &GripperConfig,
    start: Pose,
    opts: &RunOptions,
    settings: &ProgramSettings,
    mm_per_unit: f64,
    place: Option<&PlaceTarget>,
) -> Result<String> {
    let mut bad: Vec<String> = config
        .problems()
        .into_iter()
        .map(|(f, m)| format!("gripper.{f}: {m}"))
        .collect();
    if !settings.grip_height.is_finite() {
        bad.push(format!(
            "grip_height: must be a finite number, got {}",
            settings.grip_height
        ));
    }
    for (name, v) in [
        ("safe_z", settings.safe_z),
        ("feed_xy", settings.feed_xy),
        ("feed_c", settings.feed_c),
        ("feed_z", settings.feed_z),
        ("wait_timeout", settings.wait_timeout),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bad.push(format!("{name}: must be a positive number, got {v}"));
        }
    }
    let all = [start.x, start.y, start.c, start.w, opts.travel, opts.turn];
    if all.iter().any(|v| !v.is_finite()) {
        bad.push("start pose / travel: not finite".into());
    }
    let (pk, pl) = (settings.pick, place);
    let mut targets = vec![pk.x, pk.y, pk.z];
    if let Some(t) = pl {
        targets.extend([t.x, t.y, t.z, t.orientation_deg]);
    }
    if targets.iter().any(|v| !v.is_finite()) {
        bad.push("pick site / placement target: not finite".into());
    }
    if !bad.is_empty() {
        return Err(Error::Usage(format!(
            "cannot write the gripper program: {}",
            bad.join("; ")
        )));
    }
    let io = &settings.io;
    let mut s = String::new();
    let w = &mut s;
    let dir = if opts.direction < 0.0 { -1.0 } else { 1.0 };
    macro_rules! l {
        ($($t:tt)*) => { { let _ = writeln!(w, $($t)*); } };
    }
    l!(
        "(clampwise gripper program for {}, clampwise {})",
        sanitize(&settings.part_name),
        crate::VERSION
    );
    l!("(Reactive acquisition with Algorithm 1 of Teichmann 1995, section 5.1.2, then placement.)");
    l!("(Axes: X/Y table, Z spindle height, C spindle orientation = jaw closing direction, degrees CCW.)");
    l!("(Controller I/O: digital outputs M64/M65 P: open={} close={} close-until-change={} follow={};)", io.open, io.close, io.close_until_change, io.follow);
    l!("(analog output M68 E{}: jaw width mm; digital inputs M66 P L0: A2={} A1={} B1={} B2={} changed={};)", io.width_out, io.a2, io.a1, io.b1, io.b2, io.changed);
    l!("(analog input M66 E{} L0: jaw width mm; probe input = the controller's beam-changed line.)", io.width_in);
    l!(
        "(Beam spacing D = {} mm, D12 = {} mm.)",
        num(config.beam_spacing),
        num(config.d12())
    );
    for note in &settings.notes {
        l!("({})", sanitize(note));
    }
    l!("");
    l!("(--- header: millimetres, XY plane, feed per minute, work offset G54, absolute ---)");
    l!("G21 G17 G94 G90");
    l!("G54");
    l!("");
    l!("(--- settings ---)");
    l!(
        "#<safe_z> = {}  (height of rapid moves)",
        num(settings.safe_z)
    );
    l!(
        "#<grip_z> = {}  (jaw height while acquiring)",
        num(settings.pick.z + settings.grip_height)
    );
    l!(
        "#<travel> = {}  (longest translation of one probing move, mm)",
        num(opts.travel)
    );
    l!(
        "#<turn> = {}  (longest rotation of one probing move, degrees)",
        num(opts.turn)
    );
    l!("#<feed_xy> = {}", num(settings.feed_xy));
    l!("#<feed_c> = {}", num(settings.feed_c));
    l!("#<feed_z> = {}", num(settings.feed_z));
    l!(
        "#<max_iter> = {}  (safety limit on loop iterations)",
        opts.max_iterations
    );
    l!(
        "#<dir> = {}  (current rotation direction: -1 clockwise, 1 counter-clockwise)",
        num(dir)
    );
    l!(
        "#<settle> = {}  (dwell before reading the beams, s)",
        num(SETTLE_S)
    );
    l!("#<n> = 0  (transitions logged)");
    l!("#<prev> = -1  (state read at the previous iteration)");
    l!("#<e8> = 0  (entries to state 8)");
    l!("#<sense> = 0  (sense of the last translation: 1 up, -1 down, 0 none since a close or rotation)");
    l!("#<forced> = 0  (closes forced by the oscillation guard)");
    l!("#<iter> = 0");
    l!("#<done> = 0  (0 running, 1 stopped in state 8, 2 no part, 3 iteration limit, 4 beam changed while lowering)");
    l!("");
    l!("(--- the gripper this program was written for: clampwise simulate reads these ---)");
    let _ = write!(w, "{}", GripperHeader::of(config, mm_per_unit).ngc());
    l!("");
    l!("(--- approach: above the start pose, open the jaws, lower them around the part ---)");
    l!("G0 Z#<safe_z>");
    l!(
        "G0 X{} Y{} C{}",
        num(settings.pick.x + start.x),
        num(settings.pick.y + start.y),
        num(start.c)
    );
    l!(
        "M68 E{} Q{}  (jaw width target)",
        io.width_out,
        num(start.w)
    );
    l!("M64 P{}  (open the jaws to it)", io.open);
    l!(
        "M66 P{} L3 Q{}  (wait for the controller)",
        io.changed,
        num(settings.wait_timeout)
    );
    l!("M65 P{}", io.open);
    l!("G38.3 Z#<grip_z> F#<feed_z>  (lower; stops if a beam changes)");
    l!("o10 if [#5070 EQ 1]");
    l!("  (MSG, a beam changed while lowering: the part is under a beam)");
    l!("  #<done> = 4");
    l!("o10 endif");
    l!("#<bx> = #5420  (back-up pose: before the previous rotation)");
    l!("#<by> = #5421");
    l!("#<bc> = #5425");
    l!("M66 E{} L0", io.width_in);
    l!("#<bw> = #5399");
    l!("");
    l!("(--- acquisition: Algorithm 1; every action runs until the beam status changes ---)");
    l!("(A probe that tripped returns to where the change was seen: #5061-#5066, the position)");
    l!("(latched at the trip; the machine's stopping distance past it depends on feed and decel.)");
    l!("(LOGOPEN,{})", sanitize(&settings.log_file));
    l!("(LOG,transition,x_mm,y_mm,orientation_deg,width_mm,state)");
    l!("o100 while [#<done> EQ 0]");
    l!("  #<iter> = [#<iter> + 1]");
    l!("  G4 P#<settle>  (let the inputs catch up with the last move)");
    l!("  (read the four beams: 1 = interrupted)");
    for (name, line) in [("a2", io.a2), ("a1", io.a1), ("b1", io.b1), ("b2", io.b2)] {
        l!("  M66 P{line} L0");
        l!("  #<{name}> = #5399");
    }
    l!("  (interrupted beams per jaw; an outer beam implies its inner one)");
    l!("  #<ka> = [[#<a1> OR #<a2>] + #<a2>]");
    l!("  #<kb> = [[#<b1> OR #<b2>] + #<b2>]");
    l!("  (the state of Algorithm 1's table: A2 A1 B1 B2)");
    let table: [(u8, u8, u8, &str); 8] = [
        (0, 0, 0, ". . . ."),
        (1, 0, 1, ". x . ."),
        (0, 1, 2, ". . x ."),
        (1, 1, 3, ". x x ."),
        (2, 1, 4, "x x x ."),
        (1, 2, 5, ". x x x"),
        (2, 0, 6, "x x . ."),
        (0, 2, 7, ". . x x"),
    ];
    for (i, (ka, kb, st, pat)) in table.iter().enumerate() {
        let kw = if i == 0 { "if" } else { "elseif" };
        l!("  o110 {kw} [#<ka> EQ {ka} AND #<kb> EQ {kb}]");
        l!("    #<state> = {st}  ({pat})");
    }
    l!("  o110 else");
    l!("    #<state> = 8  (x x x x)");
    l!("  o110 endif");
    l!("  (log a transition: number, x, y, orientation, jaw width, state)");
    l!("  o120 if [#<state> NE #<prev>]");
    l!("    #<n> = [#<n> + 1]");
    l!("    M66 E{} L0", io.width_in);
    l!("    #<w> = #5399");
    l!("    (LOG,#<n>,#5420,#5421,#5425,#<w>,#<state>)");
    l!("    #<prev> = #<state>");
    l!("  o120 endif");
    l!("  (oscillation guard: a translation right after one of the opposite sense, with no)");
    l!("  (close or rotation between, closes the gripper instead: state 0's action)");
    l!("  #<s> = 0");
    l!("  o130 if [#<state> EQ 1 OR #<state> EQ 4 OR #<state> EQ 6]");
    l!("    #<s> = 1");
    l!("  o130 elseif [#<state> EQ 2 OR #<state> EQ 5 OR #<state> EQ 7]");
    l!("    #<s> = -1");
    l!("  o130 endif");
    l!("  #<act> = #<state>");
    l!("  o131 if [#<s> NE 0 AND #<sense> EQ [0 - #<s>]]");
    l!("    #<act> = 0");
    l!("    #<forced> = [#<forced> + 1]");
    l!("  o131 endif");
    l!("  (the state table)");
    l!("  o140 if [#<act> EQ 0]");
    l!("    (state 0: close the gripper until the beam status changes)");
    l!("    #<sense> = 0");
    l!("    M66 E{} L0", io.width_in);
    l!("    #<w0> = #5399");
    l!("    M64 P{}", io.close_until_change);
    l!(
        "    M66 P{} L3 Q{}  (wait for the change)",
        io.changed,
        num(settings.wait_timeout)
    );
    l!("    #<ok> = #5399");
    l!("    M65 P{}", io.close_until_change);
    l!("    M66 E{} L0", io.width_in);
    l!("    #<w> = #5399");
    l!("    o141 if [#<ok> LT 0 OR #<w> GE #<w0>]");
    l!("      (MSG, the jaws closed without a beam changing: no part between the jaws)");
    l!("      #<done> = 2");
    l!("    o141 endif");
    l!("  o140 elseif [#<act> EQ 1 OR #<act> EQ 6]");
    l!("    (states 1 and 6: move up, towards jaw A)");
    l!("    #<sense> = 1");
    l!("    G38.3 X[#5420 + #<travel> * COS[#5425]] Y[#5421 + #<travel> * SIN[#5425]] F#<feed_xy>");
    l!("    o142 if [#5070 EQ 1]");
    l!("      G1 X#5061 Y#5062 F#<feed_xy>  (back to where the beam status changed)");
    l!("    o142 endif");
    l!("  o140 elseif [#<act> EQ 2 OR #<act> EQ 7]");
    l!("    (states 2 and 7: move down, towards jaw B)");
    l!("    #<sense> = -1");
    l!("    G38.3 X[#5420 - #<travel> * COS[#5425]] Y[#5421 - #<travel> * SIN[#5425]] F#<feed_xy>");
    l!("    o143 if [#5070 EQ 1]");
    l!("      G1 X#5061 Y#5062 F#<feed_xy>  (back to where the beam status changed)");
    l!("    o143 endif");
    l!("  o140 elseif [#<act> EQ 3]");
    l!("    (state 3: remember the pose for back-up, rotate in the current direction)");
    l!("    #<sense> = 0");
    l!("    #<bx> = #5420");
    l!("    #<by> = #5421");
    l!("    #<bc> = #5425");
    l!("    M66 E{} L0", io.width_in);
    l!("    #<bw> = #5399");
    l!("    G38.3 C[#5425 + #<dir> * #<turn>] F#<feed_c>");
    l!("    o144 if [#5070 EQ 1]");
    l!("      G1 C#5066 F#<feed_c>  (back to where the beam status changed)");
    l!("    o144 endif");
    l!("  o140 elseif [#<act> EQ 4]");
    l!("    (state 4: move up, parallel to the jaws before the previous rotation)");
    l!("    #<sense> = 1");
    l!("    G38.3 X[#5420 + #<travel> * COS[#<bc>]] Y[#5421 + #<travel> * SIN[#<bc>]] F#<feed_xy>");
    l!("    o145 if [#5070 EQ 1]");
    l!("      G1 X#5061 Y#5062 F#<feed_xy>  (back to where the beam status changed)");
    l!("    o145 endif");
    l!("  o140 elseif [#<act> EQ 5]");
    l!("    (state 5: move down, parallel to the jaws before the previous rotation)");
    l!("    #<sense> = -1");
    l!("    G38.3 X[#5420 - #<travel> * COS[#<bc>]] Y[#5421 - #<travel> * SIN[#<bc>]] F#<feed_xy>");
    l!("    o146 if [#5070 EQ 1]");
    l!("      G1 X#5061 Y#5062 F#<feed_xy>  (back to where the beam status changed)");
    l!("    o146 endif");
    l!("  o140 else");
    l!("    (state 8: on first entry reverse the direction and back up, otherwise stop)");
    l!("    o150 if [#<e8> EQ 0]");
    l!("      #<e8> = 1");
    l!("      #<sense> = 0");
    l!("      #<dir> = [0 - #<dir>]");
    l!(
        "      M68 E{} Q#<bw>  (back-up: jaw width before the previous rotation)",
        io.width_out
    );
    l!("      M64 P{}", io.open);
    l!(
        "      M66 P{} L3 Q{}",
        io.changed,
        num(settings.wait_timeout)
    );
    l!("      M65 P{}", io.open);
    l!("      G0 X#<bx> Y#<by> C#<bc>  (back-up: pose before the previous rotation)");
    l!("    o150 else");
    l!("      #<done> = 1");
    l!("    o150 endif");
    l!("  o140 endif");
    l!("  o160 if [#<done> EQ 0 AND #<iter> GE #<max_iter>]");
    l!("    (MSG, iteration limit reached)");
    l!("    #<done> = 3");
    l!("  o160 endif");
    l!("o100 endwhile");
    l!("(LOGCLOSE)");
    l!("");
    l!("o200 if [#<done> EQ 1]");
    l!("  (--- grasp: close the jaws on the part and lift it ---)");
    l!("  M64 P{}  (close the jaws)", io.close);
    l!(
        "  M66 P{} L3 Q{}  (wait for the controller)",
        io.changed,
        num(settings.wait_timeout)
    );
    l!("  M65 P{}", io.close);
    l!(
        "  #<gx> = [#5420 - {}]  (gripper centre in the part frame)",
        num(settings.pick.x)
    );
    l!("  #<gy> = [#5421 - {}]", num(settings.pick.y));
    l!("  #<gc> = #5425");
    l!("  G0 Z#<safe_z>");
    if let Some(t) = place {
        // In mm, rounded to 1e-9 mm (the layout's metres carry 12 decimals).
        let mm = |v: f64| {
            let r = (v * mm_per_unit * 1e9).round() / 1e9;
            if r == 0.0 {
                0.0
            } else {
                r
            }
        };
        let (tx, ty, tz) = (mm(t.x), mm(t.y), mm(t.z));
        let phi = t.orientation_deg;
        l!(
            "  (--- placement: part origin to X{} Y{} Z{}, turned {} degrees ---)",
            num(tx),
            num(ty),
            num(tz),
            num(phi)
        );
        l!("  G0 X[{} + #<gx> * COS[{}] - #<gy> * SIN[{}]] Y[{} + #<gx> * SIN[{}] + #<gy> * COS[{}]] C[#<gc> + {}]",
            num(tx), num(phi), num(phi), num(ty), num(phi), num(phi), num(phi));
        l!(
            "  G1 Z{} F#<feed_z>  (down into the fixture)",
            num(tz + settings.grip_height)
        );
        l!("  M68 E{} Q{}", io.width_out, num(start.w));
        l!("  M64 P{}  (open the jaws: release the part)", io.open);
        l!(
            "  M66 P{} L3 Q{}  (wait for the controller)",
            io.changed,
            num(settings.wait_timeout)
        );
        l!("  M65 P{}", io.open);
        l!("  G0 Z#<safe_z>  (retract)");
    } else {
        l!("  (no placement target: the part is held at the safe height)");
    }
    l!("o200 else");
    l!("  (acquisition failed: see #<done>; leave the jaws open at the safe height)");
    l!("  (MSG, acquisition failed)");
    l!("  G0 Z#<safe_z>");
    l!("o200 endif");
    l!("M2");
    Ok(s)
}

/// Comments cannot contain parentheses; keep names printable.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c == '(' || c == ')' || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn io_overrides_are_checked() {
        let m = IoMap::default();
        let mut o = BTreeMap::new();
        o.insert("close".to_string(), 7);
        assert_eq!(m.with_overrides(&o).unwrap().close, 7);
        o.insert("bogus".to_string(), 1);
        o.insert("open".to_string(), 7);
        let e = m.with_overrides(&o).unwrap_err();
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(e.iter().any(|p| p.place == "gripper.io.bogus"));
    }

    #[test]
    fn program_uses_only_the_allowed_words() {
        let p = write_program(
            &GripperConfig::default(),
            Pose {
                x: 1.0,
                y: 2.0,
                c: 30.0,
                w: 60.0,
            },
            &RunOptions::default(),
            &ProgramSettings::default(),
            1000.0,
            Some(&PlaceTarget {
                x: 0.1,
                y: 0.05,
                orientation_deg: 90.0,
                z: 0.01,
            }),
        )
        .unwrap();
        for line in p.lines() {
            if line.trim_start().starts_with('o') {
                continue; // O-word keywords (while, if) are not axis words
            }
            let code = line.split('(').next().unwrap_or("");
            for bad in ["U", "V", "W", "M1"] {
                let upper = code.to_ascii_uppercase();
                if bad == "M1" {
                    assert!(!upper.contains("M1"), "{line}");
                } else {
                    assert!(
                        !upper.split_whitespace().any(|w| w.starts_with(bad)),
                        "{line}"
                    );
                }
            }
        }
        assert!(p.contains("G38.3 C[#5425 + #<dir> * #<turn>]"));
    }
}

#[cfg(test)]
mod num_tests {
    use super::num;

    #[test]
    fn numbers_read_back_exactly() {
        for v in [
            0.0,
            -0.0,
            1.5,
            57.801532545 * 1.0000000001,
            1e-7,
            -123.456789012,
            0.1 + 0.2,
        ] {
            let s = num(v);
            assert!(!s.contains('e') && s != "-0.000000", "{s}");
            assert_eq!(
                s.parse::<f64>().unwrap(),
                if v == 0.0 { 0.0 } else { v },
                "{s}"
            );
        }
        assert_eq!(num(2.0), "2.000000");
    }
}

/// What the planner needs for a gripped part: the program text and the direct run it
/// encodes (final orientation and width for the layout document).
#[derive(Debug, Clone)]
pub struct GripperProgram {
    /// The RS-274/NGC text.
    pub text: String,
    /// The direct simulation of the acquisition (same steps as the program), in work
    /// coordinates (mm): the part's origin at the pick site.
    pub run: super::parallel_jaw::Run,
    /// The start pose used (mm, degrees, part frame).
    pub start: Pose,
}

/// Writes the program for `part` (coordinates in its own units, `mm_per_unit` to mm):
/// start centred on the part at orientation `theta0_deg`, jaws open past its largest width,
/// turning `direction` (+1 CCW, −1 CW) first; the placement target from the layout.
pub fn gripper_program(
    part: &crate::part::Polygon,
    mm_per_unit: f64,
    config: &GripperConfig,
    theta0_deg: f64,
    direction: f64,
    settings: &ProgramSettings,
    place: Option<&PlaceTarget>,
) -> Result<GripperProgram> {
    if !theta0_deg.is_finite() || !mm_per_unit.is_finite() || mm_per_unit <= 0.0 {
        return Err(Error::Usage(
            "gripper program: theta0 and the unit scale must be finite (and the scale positive)"
                .into(),
        ));
    }
    let start = super::parallel_jaw::default_start(part, mm_per_unit, config, theta0_deg);
    let opts = RunOptions {
        direction: if direction < 0.0 { -1.0 } else { 1.0 },
        ..RunOptions::default()
    };
    let text = write_program(config, start, &opts, settings, mm_per_unit, place)?;
    // The direct run with the part at the pick site, in work coordinates: the same
    // arithmetic as the program on the simulator (`clampwise simulate --pick`).
    let pick = settings.pick;
    let at_pick = Pose {
        x: pick.x + start.x,
        y: pick.y + start.y,
        ..start
    };
    let run = super::parallel_jaw::simulate_direct_placed(
        part,
        mm_per_unit,
        nalgebra::Vector2::new(pick.x, pick.y),
        config.clone(),
        at_pick,
        &opts,
    );
    Ok(GripperProgram { text, run, start })
}
