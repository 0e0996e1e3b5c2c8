//! The program simulator: an interpreter for the RS-274/NGC dialect the writer emits
//! (`formats/program.md`), driving the simulated gripper of [`super::parallel_jaw`].
//!
//! Supported: line numbers `N`, comments `( )` and `;`, the active comments `LOGOPEN`,
//! `LOGAPPEND`, `LOG`, `LOGCLOSE`, `MSG`, `DEBUG`; numbered (`#1`) and named (`#<x>`)
//! parameters and `#[expr]`; expressions in `[ ]` with `** * / MOD + - EQ NE GT GE LT LE AND
//! OR XOR` and the functions `COS SIN TAN ACOS ASIN ATAN[a]/[b] ABS FIX FUP ROUND SQRT EXP
//! LN EXISTS`; O-words `if/elseif/else/endif`, `while/endwhile`, `do/while`, `break`,
//! `continue`; `G0 G1 G4 G17 G21 G38.2–G38.5 G54 G90 G94`; `M0 M2 M30 M62–M66 M68`; words
//! `X Y Z C F P Q L E N`. Anything else is an error naming line and column.
//!
//! Machine model: X/Y are the gripper centre in work coordinates (the part origin at the
//! pick site), C the orientation; Z is tracked but does not change the beams (the planar
//! model cuts the part at the jaws' height). A motion with an X, Y or C word reads the beams
//! (one control tick); a Z-only motion does not. `G38.x` with X/Y/C is
//! [`Gripper::probe_to`]; with Z only it never trips. The controller's digital outputs act
//! when set (`M62`/`M64`): open → jaws to the analog width, close → grip,
//! close-until-change → [`Gripper::close_until_change`], follow → no effect in the
//! simulation. `M66 P<changed> L1–L4` returns 1 when the last jaw command changed the beam
//! status (or completed), −1 (timeout) otherwise.

use super::parallel_jaw::{cos_deg, sin_deg, Gripper, Pose};
use super::program::IoMap;
use crate::limits::{MAX_NGC_LINE_CHARS, MAX_NGC_NESTING};
use crate::{Error, Result};
use serde::Serialize;
use std::collections::HashMap;
use std::path::Path;

/// Blocks executed before the simulator gives up (an endless loop in the program).
pub const MAX_BLOCKS: u64 = 50_000_000;

/// The lowest numbered parameter; numbered parameters go up to [`MAX_PARAM`].
pub const MAX_PARAM: u32 = 5602;

#[derive(Debug, Clone, PartialEq)]
enum Func {
    Cos,
    Sin,
    Tan,
    Acos,
    Asin,
    Abs,
    Fix,
    Fup,
    Round,
    Sqrt,
    Exp,
    Ln,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Pow,
    Mul,
    Div,
    Mod,
    Add,
    Sub,
    Eq,
    Ne,
    Gt,
    Ge,
    Lt,
    Le,
    And,
    Or,
    Xor,
}

impl Op {
    fn prec(self) -> u8 {
        match self {
            Op::Pow => 4,
            Op::Mul | Op::Div | Op::Mod => 3,
            Op::Add | Op::Sub => 2,
            Op::Eq | Op::Ne | Op::Gt | Op::Ge | Op::Lt | Op::Le => 1,
            Op::And | Op::Or | Op::Xor => 0,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Param {
    Num(u32),
    Named(String),
    Indirect(Box<Expr>),
}

#[derive(Debug, Clone, PartialEq)]
enum Expr {
    Num(f64),
    Param(Param, usize),
    Exists(String),
    Neg(Box<Expr>),
    Call(Func, Box<Expr>),
    Atan(Box<Expr>, Box<Expr>),
    Bin(Op, Box<Expr>, Box<Expr>),
}

#[derive(Debug, Clone, PartialEq)]
struct Word {
    letter: char,
    value: Expr,
    col: usize,
}

#[derive(Debug, Clone, PartialEq)]
enum Active {
    LogOpen(String),
    LogAppend(String),
    Log(String),
    LogClose,
    Msg(String),
    Debug(String),
}

#[derive(Debug, Clone, PartialEq)]
enum OKind {
    If(Expr),
    ElseIf(Expr),
    Else,
    EndIf,
    While(Expr),
    EndWhile,
    Do,
    DoWhile(Expr),
    Break,
    Continue,
}

#[derive(Debug, Clone, PartialEq)]
enum Stmt {
    Block {
        words: Vec<Word>,
        assigns: Vec<(Param, Expr, usize)>,
        active: Option<Active>,
    },
    O {
        label: String,
        kind: OKind,
        col: usize,
    },
}

#[derive(Debug, Clone)]
struct Line {
    no: usize,
    stmt: Stmt,
}

/// A parsed program, ready to run.
#[derive(Debug, Clone)]
pub struct Program {
    file: String,
    lines: Vec<Line>,
    /// For each O statement index: where control goes (see `link`).
    jump: HashMap<usize, usize>,
    /// For if/elseif/else: the endif index.
    endif_of: HashMap<usize, usize>,
}

impl Program {
    /// The file name the program was parsed from (for messages).
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The constant settings at the top of the program: every `#<name> = NUMBER`
    /// assignment before the first O-word, as (name, value, line number), in order.
    pub fn constants(&self) -> Vec<(String, f64, usize)> {
        let mut out = Vec::new();
        for line in &self.lines {
            let Stmt::Block { assigns, .. } = &line.stmt else {
                break;
            };
            for (p, e, _) in assigns {
                let value = match e {
                    Expr::Num(v) => Some(*v),
                    Expr::Neg(a) => match a.as_ref() {
                        Expr::Num(v) => Some(-*v),
                        _ => None,
                    },
                    _ => None,
                };
                if let (Param::Named(n), Some(v)) = (p, value) {
                    out.push((n.clone(), v, line.no));
                }
            }
        }
        out
    }
}

fn err(file: &str, line: usize, col: usize, msg: impl Into<String>) -> Error {
    Error::input(file, format!("line {line}, column {col}"), msg)
}

struct Scanner<'a> {
    chars: Vec<char>,
    pos: usize,
    file: &'a str,
    line: usize,
    /// Current nesting of values (brackets, unary signs, indirect parameters).
    depth: usize,
}

impl<'a> Scanner<'a> {
    fn col(&self) -> usize {
        self.pos + 1
    }
    fn skip_ws(&mut self) {
        while self.pos < self.chars.len()
            && (self.chars[self.pos] == ' ' || self.chars[self.pos] == '\t')
        {
            self.pos += 1;
        }
    }
    fn peek(&mut self) -> Option<char> {
        self.skip_ws();
        self.chars.get(self.pos).copied()
    }
    fn error(&self, msg: impl Into<String>) -> Error {
        err(self.file, self.line, self.col(), msg)
    }
    fn expect(&mut self, c: char) -> Result<()> {
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(format!("expected `{c}`")))
        }
    }
    fn keyword(&mut self, kw: &str) -> bool {
        self.skip_ws();
        let n = kw.len();
        if self.pos + n > self.chars.len() {
            return false;
        }
        let s: String = self.chars[self.pos..self.pos + n].iter().collect();
        if s.eq_ignore_ascii_case(kw) {
            self.pos += n;
            true
        } else {
            false
        }
    }
    fn number(&mut self) -> Result<f64> {
        self.skip_ws();
        let start = self.pos;
        let mut s = String::new();
        while let Some(&c) = self.chars.get(self.pos) {
            if c.is_ascii_digit() || c == '.' {
                s.push(c);
                self.pos += 1;
            } else {
                break;
            }
        }
        if s.is_empty() || s == "." {
            self.pos = start;
            return Err(self.error("expected a number"));
        }
        s.parse::<f64>()
            .map_err(|_| err(self.file, self.line, start + 1, format!("bad number `{s}`")))
    }
    fn name(&mut self) -> Result<String> {
        // After '<': up to '>', spaces removed, lower case.
        let start = self.col();
        let mut s = String::new();
        loop {
            match self.chars.get(self.pos) {
                None => return Err(err(self.file, self.line, start, "unclosed `<name>`")),
                Some('>') => {
                    self.pos += 1;
                    break;
                }
                Some(c) => {
                    if !c.is_whitespace() {
                        s.push(c.to_ascii_lowercase());
                    }
                    self.pos += 1;
                }
            }
        }
        if s.is_empty() {
            return Err(err(self.file, self.line, start, "empty parameter name"));
        }
        Ok(s)
    }
    /// Enters one more level of nesting: an error past [`MAX_NGC_NESTING`].
    fn nest(&mut self) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_NGC_NESTING {
            return Err(self.error(format!(
                "expression nested deeper than {MAX_NGC_NESTING} levels (bound of formats/limits.md; hint: compute the value in steps with #<name> = [...])"
            )));
        }
        Ok(())
    }
    /// After '#'.
    fn param(&mut self) -> Result<Param> {
        self.nest()?;
        let r = self.param_inner();
        self.depth -= 1;
        r
    }
    fn param_inner(&mut self) -> Result<Param> {
        match self.peek() {
            Some('<') => {
                self.pos += 1;
                Ok(Param::Named(self.name()?))
            }
            Some('[') => {
                self.pos += 1;
                let e = self.expr()?;
                self.expect(']')?;
                Ok(Param::Indirect(Box::new(e)))
            }
            Some('#') => {
                self.pos += 1;
                let inner = self.param()?;
                let c = self.col();
                Ok(Param::Indirect(Box::new(Expr::Param(inner, c))))
            }
            Some(c) if c.is_ascii_digit() => {
                let col = self.col();
                let v = self.number()?;
                if v.fract() != 0.0 || v < 1.0 || v > MAX_PARAM as f64 {
                    return Err(err(
                        self.file,
                        self.line,
                        col,
                        format!("parameter number {v} is not an integer in 1..{MAX_PARAM}"),
                    ));
                }
                Ok(Param::Num(v as u32))
            }
            _ => {
                Err(self.error("expected a parameter number, `<name>` or `[expression]` after `#`"))
            }
        }
    }
    /// A real value: number, parameter, [expr], unary function, or a signed one.
    fn value(&mut self) -> Result<Expr> {
        self.nest()?;
        let r = self.value_inner();
        self.depth -= 1;
        r
    }
    fn value_inner(&mut self) -> Result<Expr> {
        let col = self.col();
        match self.peek() {
            Some('-') => {
                self.pos += 1;
                Ok(Expr::Neg(Box::new(self.value()?)))
            }
            Some('+') => {
                self.pos += 1;
                self.value()
            }
            Some('[') => {
                self.pos += 1;
                let e = self.expr()?;
                self.expect(']')?;
                Ok(e)
            }
            Some('#') => {
                self.pos += 1;
                let c = self.col();
                let _ = col;
                Ok(Expr::Param(self.param()?, c.saturating_sub(1)))
            }
            Some(c) if c.is_ascii_digit() || c == '.' => Ok(Expr::Num(self.number()?)),
            Some(c) if c.is_ascii_alphabetic() => {
                let funcs: [(&str, Option<Func>); 14] = [
                    ("EXISTS", None),
                    ("ATAN", None),
                    ("ACOS", Some(Func::Acos)),
                    ("ASIN", Some(Func::Asin)),
                    ("COS", Some(Func::Cos)),
                    ("SIN", Some(Func::Sin)),
                    ("TAN", Some(Func::Tan)),
                    ("ABS", Some(Func::Abs)),
                    ("FIX", Some(Func::Fix)),
                    ("FUP", Some(Func::Fup)),
                    ("ROUND", Some(Func::Round)),
                    ("SQRT", Some(Func::Sqrt)),
                    ("EXP", Some(Func::Exp)),
                    ("LN", Some(Func::Ln)),
                ];
                for (kw, f) in funcs {
                    if self.keyword(kw) {
                        if kw == "EXISTS" {
                            self.expect('[')?;
                            self.expect('#')?;
                            self.expect('<')?;
                            let n = self.name()?;
                            self.expect(']')?;
                            return Ok(Expr::Exists(n));
                        }
                        self.expect('[')?;
                        let a = self.expr()?;
                        self.expect(']')?;
                        if kw == "ATAN" {
                            self.expect('/')?;
                            self.expect('[')?;
                            let b = self.expr()?;
                            self.expect(']')?;
                            return Ok(Expr::Atan(Box::new(a), Box::new(b)));
                        }
                        return Ok(Expr::Call(f.unwrap_or(Func::Abs), Box::new(a)));
                    }
                }
                Err(err(
                    self.file,
                    self.line,
                    col,
                    format!("unknown function or operator at `{c}`"),
                ))
            }
            Some(c) => Err(err(
                self.file,
                self.line,
                col,
                format!("expected a value, found `{c}`"),
            )),
            None => Err(err(
                self.file,
                self.line,
                col,
                "expected a value at the end of the line",
            )),
        }
    }
    fn op(&mut self) -> Option<Op> {
        let save = self.pos;
        let ops: [(&str, Op); 15] = [
            ("**", Op::Pow),
            ("*", Op::Mul),
            ("/", Op::Div),
            ("MOD", Op::Mod),
            ("+", Op::Add),
            ("-", Op::Sub),
            ("EQ", Op::Eq),
            ("NE", Op::Ne),
            ("GT", Op::Gt),
            ("GE", Op::Ge),
            ("LT", Op::Lt),
            ("LE", Op::Le),
            ("AND", Op::And),
            ("OR", Op::Or),
            ("XOR", Op::Xor),
        ];
        for (s, o) in ops {
            if self.keyword(s) {
                return Some(o);
            }
        }
        self.pos = save;
        None
    }
    /// Inside brackets: values joined by binary operators, by precedence.
    fn expr(&mut self) -> Result<Expr> {
        let mut vals = vec![self.value()?];
        let mut ops: Vec<Op> = Vec::new();
        while self.peek() != Some(']') {
            let col = self.col();
            let Some(o) = self.op() else {
                return Err(err(
                    self.file,
                    self.line,
                    col,
                    "expected an operator or `]`",
                ));
            };
            while let Some(&top) = ops.last() {
                if top.prec() >= o.prec() {
                    ops.pop();
                    let b = vals.pop().unwrap_or(Expr::Num(0.0));
                    let a = vals.pop().unwrap_or(Expr::Num(0.0));
                    vals.push(Expr::Bin(top, Box::new(a), Box::new(b)));
                } else {
                    break;
                }
            }
            ops.push(o);
            vals.push(self.value()?);
        }
        while let Some(top) = ops.pop() {
            let b = vals.pop().unwrap_or(Expr::Num(0.0));
            let a = vals.pop().unwrap_or(Expr::Num(0.0));
            vals.push(Expr::Bin(top, Box::new(a), Box::new(b)));
        }
        Ok(vals.pop().unwrap_or(Expr::Num(0.0)))
    }
}

const LETTERS: &str = "GMXYZCFPQLEN";

fn parse_active(text: &str) -> Option<Active> {
    let (head, rest) = match text.find(',') {
        Some(i) => (&text[..i], Some(&text[i + 1..])),
        None => (text, None),
    };
    let h = head.trim().to_ascii_uppercase();
    let r = rest.unwrap_or("").to_string();
    match (h.as_str(), rest.is_some()) {
        ("LOGOPEN", true) => Some(Active::LogOpen(r.trim().to_string())),
        ("LOGAPPEND", true) => Some(Active::LogAppend(r.trim().to_string())),
        ("LOG", true) => Some(Active::Log(r)),
        ("LOGCLOSE", _) => Some(Active::LogClose),
        ("MSG", true) => Some(Active::Msg(r)),
        ("DEBUG", true) => Some(Active::Debug(r)),
        _ => None,
    }
}

fn parse_line(file: &str, no: usize, text: &str) -> Result<Option<Stmt>> {
    // ';' comments run to the end of the line (outside parentheses).
    let mut chars: Vec<char> = Vec::new();
    let mut depth = 0;
    for c in text.chars() {
        if c == '(' {
            depth += 1;
        } else if c == ')' {
            depth -= 1;
        } else if c == ';' && depth == 0 {
            break;
        }
        chars.push(c);
    }
    let mut sc = Scanner {
        chars,
        pos: 0,
        file,
        line: no,
        depth: 0,
    };
    // Leading line number.
    if matches!(sc.peek(), Some('N' | 'n')) {
        sc.pos += 1;
        sc.number()?;
    }
    // O-word.
    if matches!(sc.peek(), Some('O' | 'o')) {
        let col = sc.col();
        sc.pos += 1;
        let label = if sc.peek() == Some('<') {
            sc.pos += 1;
            format!("<{}>", sc.name()?)
        } else {
            let v = sc.number()?;
            format!("{}", v as u64)
        };
        let kcol = sc.col();
        let kind = if sc.keyword("elseif") {
            OKind::ElseIf(bracketed(&mut sc)?)
        } else if sc.keyword("endif") {
            OKind::EndIf
        } else if sc.keyword("else") {
            OKind::Else
        } else if sc.keyword("if") {
            OKind::If(bracketed(&mut sc)?)
        } else if sc.keyword("endwhile") {
            OKind::EndWhile
        } else if sc.keyword("while") {
            OKind::While(bracketed(&mut sc)?)
        } else if sc.keyword("do") {
            OKind::Do
        } else if sc.keyword("break") {
            OKind::Break
        } else if sc.keyword("continue") {
            OKind::Continue
        } else {
            return Err(err(file, no, kcol, "unsupported O-word (use if/elseif/else/endif, while/endwhile, do/while, break, continue)"));
        };
        // Only comments may follow.
        while let Some(c) = sc.peek() {
            if c == '(' {
                skip_comment(&mut sc)?;
            } else {
                return Err(sc.error(format!("unexpected `{c}` after the O-word")));
            }
        }
        return Ok(Some(Stmt::O { label, kind, col }));
    }
    let mut words = Vec::new();
    let mut assigns = Vec::new();
    let mut active = None;
    let mut any = false;
    while let Some(c) = sc.peek() {
        any = true;
        let col = sc.col();
        if c == '(' {
            let text = skip_comment(&mut sc)?;
            if active.is_none() {
                active = parse_active(&text);
            }
        } else if c == '#' {
            sc.pos += 1;
            let p = sc.param()?;
            sc.expect('=')?;
            let e = sc.value()?;
            assigns.push((p, e, col));
        } else if c.is_ascii_alphabetic() {
            let l = c.to_ascii_uppercase();
            if !LETTERS.contains(l) {
                return Err(err(
                    file,
                    no,
                    col,
                    format!("unsupported word `{l}` (the gripper dialect uses the words G, M, X, Y, Z, C, F, P, Q, L, E and N)"),
                ));
            }
            sc.pos += 1;
            let value = sc.value()?;
            if l == 'G' || l == 'M' {
                let Expr::Num(v) = value else {
                    return Err(err(
                        file,
                        no,
                        col,
                        format!("{l} numbers must be written literally"),
                    ));
                };
                let ok = if l == 'G' {
                    [
                        0.0, 1.0, 4.0, 17.0, 21.0, 38.2, 38.3, 38.4, 38.5, 54.0, 90.0, 94.0,
                    ]
                    .iter()
                    .any(|g| (g - v).abs() < 1e-9)
                } else {
                    [0.0, 2.0, 30.0, 62.0, 63.0, 64.0, 65.0, 66.0, 68.0].contains(&v)
                };
                if !ok {
                    return Err(err(
                        file,
                        no,
                        col,
                        format!("unsupported code {l}{v} (see formats/program.md for the dialect)"),
                    ));
                }
            }
            if l != 'N' {
                words.push(Word {
                    letter: l,
                    value,
                    col,
                });
            }
        } else {
            return Err(err(file, no, col, format!("unexpected `{c}`")));
        }
    }
    if !any {
        return Ok(None);
    }
    if words.is_empty() && assigns.is_empty() && active.is_none() {
        return Ok(None);
    }
    Ok(Some(Stmt::Block {
        words,
        assigns,
        active,
    }))
}

fn bracketed(sc: &mut Scanner) -> Result<Expr> {
    sc.expect('[')?;
    let e = sc.expr()?;
    sc.expect(']')?;
    Ok(e)
}

fn skip_comment(sc: &mut Scanner) -> Result<String> {
    let col = sc.col();
    sc.pos += 1; // '('
    let mut s = String::new();
    loop {
        match sc.chars.get(sc.pos) {
            None => return Err(err(sc.file, sc.line, col, "unclosed comment `(`")),
            Some(')') => {
                sc.pos += 1;
                return Ok(s);
            }
            Some('(') => return Err(err(sc.file, sc.line, sc.pos + 1, "nested `(` in a comment")),
            Some(&c) => {
                s.push(c);
                sc.pos += 1;
            }
        }
    }
}

/// An open O-word structure while linking: (label, kind: 'i' if, 'w' while, 'd' do,
/// statement index, branch indices, line, column).
type Frame = (String, char, usize, Vec<usize>, usize, usize);

impl Program {
    /// Parses a program; `file` names it in errors. Every O-word structure is checked for
    /// balance.
    pub fn parse(file: &str, text: &str) -> Result<Program> {
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let no = i + 1;
            let t = raw.trim_end_matches('\r');
            let trimmed = t.trim();
            if trimmed.is_empty() || trimmed == "%" {
                continue;
            }
            let len = t.chars().count();
            if len > MAX_NGC_LINE_CHARS {
                return Err(err(
                    file,
                    no,
                    MAX_NGC_LINE_CHARS + 1,
                    format!("line is {len} characters long; LinuxCNC reads at most {MAX_NGC_LINE_CHARS} (bound of formats/limits.md; hint: split the block)"),
                ));
            }
            if trimmed.starts_with('/') {
                return Err(err(
                    file,
                    no,
                    t.find('/').unwrap_or(0) + 1,
                    "block delete `/` is not supported",
                ));
            }
            if let Some(stmt) = parse_line(file, no, t)? {
                lines.push(Line { no, stmt });
            }
        }
        let mut p = Program {
            file: file.to_string(),
            lines,
            jump: HashMap::new(),
            endif_of: HashMap::new(),
        };
        p.link()?;
        Ok(p)
    }

    fn link(&mut self) -> Result<()> {
        let mut stack: Vec<Frame> = Vec::new();
        let f = self.file.clone();
        for (i, l) in self.lines.iter().enumerate() {
            let Stmt::O { label, kind, col } = &l.stmt else {
                continue;
            };
            let open = |stack: &Vec<Frame>, k: char, what: &str| -> Result<usize> {
                match stack.last() {
                    Some(top) if top.0 == *label && top.1 == k => Ok(stack.len() - 1),
                    Some(top) => Err(err(
                        &f,
                        l.no,
                        *col,
                        format!(
                            "o{label} {what} does not match the open o{} at line {}",
                            top.0, top.4
                        ),
                    )),
                    None => Err(err(
                        &f,
                        l.no,
                        *col,
                        format!("o{label} {what} without a matching opening O-word"),
                    )),
                }
            };
            match kind {
                OKind::If(_) => stack.push((label.clone(), 'i', i, vec![i], l.no, *col)),
                OKind::ElseIf(_) | OKind::Else => {
                    let what = if matches!(kind, OKind::Else) {
                        "else"
                    } else {
                        "elseif"
                    };
                    let k = open(&stack, 'i', what)?;
                    let after_else = stack[k].3.last().is_some_and(|&b| {
                        matches!(
                            self.lines[b].stmt,
                            Stmt::O {
                                kind: OKind::Else,
                                ..
                            }
                        )
                    });
                    if after_else {
                        return Err(err(
                            &f,
                            l.no,
                            *col,
                            format!("o{label} {what} after o{label} else (hint: else must be the last branch before endif)"),
                        ));
                    }
                    stack[k].3.push(i);
                }
                OKind::EndIf => {
                    let k = open(&stack, 'i', "endif")?;
                    let (_, _, _, branches, _, _) = stack.remove(k);
                    let mut all = branches.clone();
                    all.push(i);
                    for w in all.windows(2) {
                        self.jump.insert(w[0], w[1]);
                    }
                    for b in branches {
                        self.endif_of.insert(b, i);
                    }
                }
                OKind::While(_) => {
                    // A while closing a do.
                    if let Some(top) = stack.last() {
                        if top.0 == *label && top.1 == 'd' {
                            let (_, _, d, _, _, _) = stack.pop().unwrap_or_default();
                            self.jump.insert(i, d);
                            self.jump.insert(d, i);
                            continue;
                        }
                    }
                    stack.push((label.clone(), 'w', i, vec![], l.no, *col));
                }
                OKind::Do => stack.push((label.clone(), 'd', i, vec![], l.no, *col)),
                OKind::EndWhile => {
                    let k = open(&stack, 'w', "endwhile")?;
                    let (_, _, w, _, _, _) = stack.remove(k);
                    self.jump.insert(i, w);
                    self.jump.insert(w, i);
                }
                OKind::Break | OKind::Continue => {
                    let found = stack
                        .iter()
                        .rev()
                        .find(|t| t.0 == *label && (t.1 == 'w' || t.1 == 'd'));
                    match found {
                        Some(t) => {
                            self.jump.insert(i, t.2);
                        }
                        None => {
                            return Err(err(
                                &f,
                                l.no,
                                *col,
                                format!("o{label} break/continue outside a loop o{label}"),
                            ))
                        }
                    }
                }
                OKind::DoWhile(_) => {}
            }
        }
        if let Some(top) = stack.last() {
            return Err(err(&f, top.4, top.5, format!("o{} is never closed", top.0)));
        }
        // do ... while: re-tag the closing whiles.
        let mut fix = Vec::new();
        for (i, l) in self.lines.iter().enumerate() {
            if let Stmt::O {
                kind: OKind::While(e),
                ..
            } = &l.stmt
            {
                if let Some(&d) = self.jump.get(&i) {
                    if d < i {
                        if let Stmt::O {
                            kind: OKind::Do, ..
                        } = &self.lines[d].stmt
                        {
                            fix.push((i, e.clone()));
                        }
                    }
                }
            }
        }
        for (i, e) in fix {
            if let Stmt::O { kind, .. } = &mut self.lines[i].stmt {
                *kind = OKind::DoWhile(e);
            }
        }
        Ok(())
    }
}

/// What the program did.
#[derive(Debug, Clone, Serialize)]
pub struct ProgramRun {
    /// Lines written with `LOG` (after the last `LOGOPEN`), as text.
    pub log: Vec<String>,
    /// Messages (`MSG`, `DEBUG`), in order.
    pub messages: Vec<String>,
    /// The pose when the grip command was given (the end of acquisition), if it was.
    pub grasp: Option<Pose>,
    /// The pose at the end of the program (mm, degrees; centre in work coordinates minus
    /// the pick offset, i.e. the part frame).
    pub final_pose: Pose,
    /// Final Z (mm).
    pub final_z: f64,
    /// Named parameters at the end (sorted by name).
    pub parameters: Vec<(String, f64)>,
    /// Blocks executed.
    pub blocks: u64,
    /// The run stopped because the gripper took more control ticks than its step budget
    /// ([`Gripper::step_budget`]); the message is also the last of `messages`.
    pub over_budget: bool,
}

/// Runs a parsed program against a gripper. `pick` is the work position of the part
/// origin (mm).
pub fn run_program(
    prog: &Program,
    g: &mut Gripper,
    io: &IoMap,
    pick: (f64, f64),
) -> Result<ProgramRun> {
    let mut m = Machine {
        prog,
        g,
        io: io.clone(),
        pick,
        z: 0.0,
        named: HashMap::new(),
        numbered: HashMap::new(),
        feed: 0.0,
        motion: None,
        analog_out: HashMap::new(),
        pending_change: None,
        log: Vec::new(),
        messages: Vec::new(),
        grasp: None,
        ended: false,
    };
    let mut pc = 0usize;
    let mut blocks = 0u64;
    let mut over_budget = false;
    while pc < prog.lines.len() && !m.ended {
        if m.g.over_budget() {
            over_budget = true;
            let no = prog.lines[pc.saturating_sub(1)].no;
            m.messages.push(format!(
                "stopped at line {no}: the simulation passed its step budget of {} control ticks (derived from the part's hull, the jaw opening and the control ticks); the program does not converge on this part",
                m.g.step_budget()
            ));
            break;
        }
        blocks += 1;
        if blocks > MAX_BLOCKS {
            let l = &prog.lines[pc];
            return Err(err(
                &prog.file,
                l.no,
                1,
                format!("the program did not end within {MAX_BLOCKS} blocks (endless loop?)"),
            ));
        }
        let line = &prog.lines[pc];
        match &line.stmt {
            Stmt::Block {
                words,
                assigns,
                active,
            } => {
                m.block(line.no, words, assigns, active)?;
                pc += 1;
            }
            Stmt::O { kind, .. } => {
                let jump = |i: usize| prog.jump.get(&i).copied().unwrap_or(i + 1);
                pc = match kind {
                    OKind::If(e) => {
                        if m.eval(line.no, e)? != 0.0 {
                            pc + 1
                        } else {
                            // Try the following branches.
                            let mut j = jump(pc);
                            loop {
                                match &prog.lines[j].stmt {
                                    Stmt::O {
                                        kind: OKind::ElseIf(c),
                                        ..
                                    } => {
                                        if m.eval(prog.lines[j].no, c)? != 0.0 {
                                            break j + 1;
                                        }
                                        j = jump(j);
                                    }
                                    Stmt::O {
                                        kind: OKind::Else, ..
                                    } => break j + 1,
                                    _ => break j + 1, // endif
                                }
                            }
                        }
                    }
                    // Reached the end of a taken branch.
                    OKind::ElseIf(_) | OKind::Else => {
                        prog.endif_of.get(&pc).copied().unwrap_or(pc) + 1
                    }
                    OKind::EndIf => pc + 1,
                    OKind::While(e) => {
                        if m.eval(line.no, e)? != 0.0 {
                            pc + 1
                        } else {
                            jump(pc) + 1
                        }
                    }
                    OKind::EndWhile => jump(pc),
                    OKind::Do => pc + 1,
                    OKind::DoWhile(e) => {
                        if m.eval(line.no, e)? != 0.0 {
                            jump(pc) + 1
                        } else {
                            pc + 1
                        }
                    }
                    OKind::Break => {
                        let head = jump(pc);
                        jump(head) + 1
                    }
                    OKind::Continue => {
                        let head = jump(pc);
                        match &prog.lines[head].stmt {
                            Stmt::O {
                                kind: OKind::Do, ..
                            } => jump(head),
                            _ => head,
                        }
                    }
                };
            }
        }
    }
    let mut parameters: Vec<(String, f64)> = m.named.iter().map(|(k, v)| (k.clone(), *v)).collect();
    parameters.sort_by(|a, b| a.0.cmp(&b.0));
    let final_pose = m.g.pose();
    Ok(ProgramRun {
        log: m.log,
        messages: m.messages,
        grasp: m.grasp,
        final_pose,
        final_z: m.z,
        parameters,
        blocks,
        over_budget,
    })
}

struct Machine<'a> {
    prog: &'a Program,
    g: &'a mut Gripper,
    io: IoMap,
    pick: (f64, f64),
    z: f64,
    named: HashMap<String, f64>,
    numbered: HashMap<u32, f64>,
    feed: f64,
    motion: Option<f64>,
    analog_out: HashMap<u32, f64>,
    pending_change: Option<bool>,
    log: Vec<String>,
    messages: Vec<String>,
    grasp: Option<Pose>,
    ended: bool,
}

fn bool_f(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

impl Machine<'_> {
    fn error(&self, line: usize, col: usize, msg: impl Into<String>) -> Error {
        err(&self.prog.file, line, col, msg)
    }

    fn work(&self) -> (f64, f64, f64) {
        let p = self.g.pose();
        (p.x + self.pick.0, p.y + self.pick.1, p.c)
    }

    fn read_param(&self, line: usize, p: &Param, col: usize) -> Result<f64> {
        match p {
            Param::Named(n) => self.named.get(n).copied().ok_or_else(|| {
                self.error(
                    line,
                    col,
                    format!("parameter #<{n}> is used before it is set"),
                )
            }),
            Param::Num(k) => Ok(self
                .system(*k)
                .unwrap_or_else(|| self.numbered.get(k).copied().unwrap_or(0.0))),
            Param::Indirect(e) => {
                let v = self.eval(line, e)?;
                if v.fract() != 0.0 || v < 1.0 || v > MAX_PARAM as f64 {
                    return Err(self.error(
                        line,
                        col,
                        format!("parameter number {v} is not an integer in 1..{MAX_PARAM}"),
                    ));
                }
                self.read_param(line, &Param::Num(v as u32), col)
            }
        }
    }

    fn system(&self, k: u32) -> Option<f64> {
        let (x, y, c) = self.work();
        match k {
            5420 => Some(x),
            5421 => Some(y),
            5422 => Some(self.z),
            5423 | 5424 => Some(0.0),
            5425 => Some(c),
            _ => None,
        }
    }

    fn eval(&self, line: usize, e: &Expr) -> Result<f64> {
        let v = match e {
            Expr::Num(v) => *v,
            Expr::Param(p, col) => self.read_param(line, p, *col)?,
            Expr::Exists(n) => bool_f(self.named.contains_key(n)),
            Expr::Neg(a) => -self.eval(line, a)?,
            Expr::Call(f, a) => {
                let x = self.eval(line, a)?;
                match f {
                    Func::Cos => cos_deg(x),
                    Func::Sin => sin_deg(x),
                    Func::Tan => x.to_radians().tan(),
                    Func::Acos => x.acos().to_degrees(),
                    Func::Asin => x.asin().to_degrees(),
                    Func::Abs => x.abs(),
                    Func::Fix => x.floor(),
                    Func::Fup => x.ceil(),
                    Func::Round => x.round(),
                    Func::Sqrt => x.sqrt(),
                    Func::Exp => x.exp(),
                    Func::Ln => x.ln(),
                }
            }
            Expr::Atan(a, b) => self.eval(line, a)?.atan2(self.eval(line, b)?).to_degrees(),
            Expr::Bin(op, a, b) => {
                let x = self.eval(line, a)?;
                let y = self.eval(line, b)?;
                match op {
                    Op::Pow => x.powf(y),
                    Op::Mul => x * y,
                    Op::Div => {
                        if y == 0.0 {
                            return Err(self.error(line, 1, "division by zero"));
                        }
                        x / y
                    }
                    Op::Mod => x.rem_euclid(y),
                    Op::Add => x + y,
                    Op::Sub => x - y,
                    Op::Eq => bool_f(x == y),
                    Op::Ne => bool_f(x != y),
                    Op::Gt => bool_f(x > y),
                    Op::Ge => bool_f(x >= y),
                    Op::Lt => bool_f(x < y),
                    Op::Le => bool_f(x <= y),
                    Op::And => bool_f(x != 0.0 && y != 0.0),
                    Op::Or => bool_f(x != 0.0 || y != 0.0),
                    Op::Xor => bool_f((x != 0.0) != (y != 0.0)),
                }
            }
        };
        if !v.is_finite() {
            return Err(self.error(line, 1, "an expression is not a finite number"));
        }
        Ok(v)
    }

    fn substitute(&self, line: usize, text: &str) -> Result<String> {
        let chars: Vec<char> = text.chars().collect();
        let mut out = String::new();
        let mut i = 0;
        while i < chars.len() {
            if chars[i] == '#' {
                let mut sc = Scanner {
                    chars: chars.clone(),
                    pos: i + 1,
                    file: &self.prog.file,
                    line,
                    depth: 0,
                };
                if let Ok(p) = sc.param() {
                    let v = self.read_param(line, &p, i + 1)?;
                    out.push_str(&format!("{v:.6}"));
                    i = sc.pos;
                    continue;
                }
            }
            out.push(chars[i]);
            i += 1;
        }
        Ok(out)
    }

    fn block(
        &mut self,
        line: usize,
        words: &[Word],
        assigns: &[(Param, Expr, usize)],
        active: &Option<Active>,
    ) -> Result<()> {
        // Values first (parameters set on a line take effect after it is read).
        let mut vals: Vec<(char, f64, usize)> = Vec::with_capacity(words.len());
        for w in words {
            vals.push((w.letter, self.eval(line, &w.value)?, w.col));
        }
        let mut sets = Vec::with_capacity(assigns.len());
        for (p, e, col) in assigns {
            let v = self.eval(line, e)?;
            let target = match p {
                Param::Indirect(ie) => {
                    let k = self.eval(line, ie)?;
                    if k.fract() != 0.0 || k < 1.0 || k > MAX_PARAM as f64 {
                        return Err(self.error(
                            line,
                            *col,
                            format!("parameter number {k} is not an integer in 1..{MAX_PARAM}"),
                        ));
                    }
                    Param::Num(k as u32)
                }
                other => other.clone(),
            };
            sets.push((target, v));
        }
        for (p, v) in sets {
            match p {
                Param::Named(n) => {
                    self.named.insert(n, v);
                }
                Param::Num(k) => {
                    self.numbered.insert(k, v);
                }
                Param::Indirect(_) => {}
            }
        }
        if let Some(a) = active {
            match a {
                Active::LogOpen(_) | Active::LogAppend(_) => {
                    if matches!(a, Active::LogOpen(_)) {
                        self.log.clear();
                    }
                }
                Active::Log(t) => {
                    let s = self.substitute(line, t)?;
                    self.log.push(s);
                }
                Active::LogClose => {}
                Active::Msg(t) => self.messages.push(t.trim().to_string()),
                Active::Debug(t) => {
                    let s = self.substitute(line, t)?;
                    self.messages.push(s.trim().to_string());
                }
            }
        }
        let get = |l: char| vals.iter().find(|v| v.0 == l).map(|v| (v.1, v.2));
        for (l, _, col) in &vals {
            if vals
                .iter()
                .filter(|v| v.0 == *l && *l != 'G' && *l != 'M')
                .count()
                > 1
            {
                return Err(self.error(line, *col, format!("word {l} appears twice")));
            }
        }
        if let Some((f, col)) = get('F') {
            if f < 0.0 {
                return Err(self.error(line, col, "negative feed rate"));
            }
            self.feed = f;
        }
        let ms: Vec<(f64, usize)> = vals
            .iter()
            .filter(|v| v.0 == 'M')
            .map(|v| (v.1, v.2))
            .collect();
        let gs: Vec<(f64, usize)> = vals
            .iter()
            .filter(|v| v.0 == 'G')
            .map(|v| (v.1, v.2))
            .collect();
        let motion: Vec<usize> = gs
            .iter()
            .filter(|(g, _)| {
                [0.0, 1.0, 2.0, 3.0, 38.2, 38.3, 38.4, 38.5, 80.0]
                    .iter()
                    .any(|m| (g - m).abs() < 1e-9)
            })
            .map(|&(_, c)| c)
            .collect();
        if motion.len() > 1 {
            return Err(self.error(
                line,
                motion[1],
                "two G codes of the motion group in one block (hint: put each motion on its own line)",
            ));
        }
        for &(mv, col) in &ms {
            let mi = mv.round() as i64;
            match mi {
                62..=65 => {
                    let (p, pcol) = get('P').ok_or_else(|| {
                        self.error(line, col, format!("M{mi} needs a P word (the output)"))
                    })?;
                    if !(p >= 0.0 && p.fract() == 0.0 && p <= u32::MAX as f64) {
                        return Err(self.error(
                            line,
                            pcol,
                            format!("M{mi} P{p}: the output number must be an integer ≥ 0"),
                        ));
                    }
                    if mi == 62 || mi == 64 {
                        self.output_on(p as u32);
                    }
                }
                66 => {
                    let l = get('L').map(|v| v.0).unwrap_or(0.0) as i64;
                    let r = if let Some((p, _)) = get('P') {
                        let p = p as u32;
                        if l == 0 {
                            let b = self.g.status();
                            if p == self.io.a2 {
                                bool_f(b.a2)
                            } else if p == self.io.a1 {
                                bool_f(b.a1)
                            } else if p == self.io.b1 {
                                bool_f(b.b1)
                            } else if p == self.io.b2 {
                                bool_f(b.b2)
                            } else {
                                0.0
                            }
                        } else if (1..=4).contains(&l) {
                            if p == self.io.changed {
                                match self.pending_change.take() {
                                    Some(true) => 1.0,
                                    _ => -1.0,
                                }
                            } else {
                                -1.0
                            }
                        } else {
                            return Err(self.error(
                                line,
                                col,
                                format!("M66 wait mode L{l} is not 0–4"),
                            ));
                        }
                    } else if let Some((e, _)) = get('E') {
                        if l != 0 {
                            return Err(self.error(line, col, "M66 E (analog input) only with L0"));
                        }
                        if e as u32 == self.io.width_in {
                            self.g.pose().w
                        } else {
                            0.0
                        }
                    } else {
                        return Err(self.error(
                            line,
                            col,
                            "M66 needs a P (digital) or E (analog) word",
                        ));
                    };
                    self.numbered.insert(5399, r);
                }
                68 => {
                    let (e, _) = get('E').ok_or_else(|| {
                        self.error(line, col, "M68 needs an E word (the analog output)")
                    })?;
                    let (q, _) = get('Q')
                        .ok_or_else(|| self.error(line, col, "M68 needs a Q word (the value)"))?;
                    self.analog_out.insert(e as u32, q);
                }
                _ => {}
            }
        }
        // G4 P<seconds>: a dwell. The simulated machine does not move meanwhile and its
        // controller's inputs are always current, so it only checks the word.
        if let Some(&(_, col)) = gs.iter().find(|(gv, _)| (gv - 4.0).abs() < 1e-9) {
            let p = vals.iter().find(|v| v.0 == 'P').map(|v| v.1);
            match p {
                Some(p) if p.is_finite() && p >= 0.0 => {}
                _ => {
                    return Err(self.error(
                        line,
                        col,
                        "G4 needs a P word: the dwell in seconds, 0 or more",
                    ))
                }
            }
            if vals.iter().any(|v| "XYZC".contains(v.0)) {
                return Err(self.error(line, col, "G4 takes no axis words"));
            }
        }
        let mut motion = self.motion;
        for &(gv, _) in &gs {
            if [0.0, 1.0, 38.2, 38.3, 38.4, 38.5]
                .iter()
                .any(|m| (m - gv).abs() < 1e-9)
            {
                motion = Some(gv);
            }
        }
        let axes: Vec<(char, f64, usize)> = vals
            .iter()
            .filter(|v| "XYZC".contains(v.0))
            .copied()
            .collect();
        let explicit_motion = gs.iter().any(|(gv, _)| {
            [0.0, 1.0, 38.2, 38.3, 38.4, 38.5]
                .iter()
                .any(|m| (m - gv).abs() < 1e-9)
        });
        if !axes.is_empty() || explicit_motion {
            let Some(mode) = motion else {
                return Err(self.error(
                    line,
                    axes.first().map(|a| a.2).unwrap_or(1),
                    "axis words without a motion mode (G0, G1 or G38.x)",
                ));
            };
            self.motion = Some(mode);
            if !axes.is_empty() {
                self.do_motion(
                    line,
                    mode,
                    &axes,
                    gs.first().map(|g| g.1).unwrap_or(axes[0].2),
                )?;
            }
        }
        if ms
            .iter()
            .any(|(mv, _)| *mv == 2.0 || *mv == 30.0 || *mv == 0.0)
        {
            self.ended = ms.iter().any(|(mv, _)| *mv == 2.0 || *mv == 30.0);
        }
        Ok(())
    }

    fn output_on(&mut self, p: u32) {
        let io = self.io.clone();
        if p == io.close_until_change {
            let w0 = self.g.pose().w;
            let changed = self.g.close_until_change();
            self.pending_change = Some(changed && self.g.pose().w < w0);
        } else if p == io.open {
            let w = self
                .analog_out
                .get(&io.width_out)
                .copied()
                .unwrap_or(self.g.config().max_width);
            self.g.set_width(w);
            self.pending_change = Some(true);
        } else if p == io.close {
            if self.grasp.is_none() {
                self.grasp = Some(self.g.pose());
            }
            let ok = self.g.grip();
            self.pending_change = Some(ok);
        }
    }

    fn do_motion(
        &mut self,
        line: usize,
        mode: f64,
        axes: &[(char, f64, usize)],
        col: usize,
    ) -> Result<()> {
        let (x0, y0, c0) = self.work();
        let get = |l: char| axes.iter().find(|a| a.0 == l).map(|a| a.1);
        let x = get('X').unwrap_or(x0);
        let y = get('Y').unwrap_or(y0);
        let c = get('C').unwrap_or(c0);
        let z = get('Z').unwrap_or(self.z);
        let planar = get('X').is_some() || get('Y').is_some() || get('C').is_some();
        let (px, py) = (x - self.pick.0, y - self.pick.1);
        if mode == 0.0 {
            self.z = z;
            if planar {
                self.g.move_to(px, py, c);
            }
            return Ok(());
        }
        if self.feed <= 0.0 {
            return Err(self.error(line, col, "a feed move or probe with no feed rate (set F)"));
        }
        if mode == 1.0 {
            self.z = z;
            if planar {
                self.g.move_to(px, py, c);
            }
            return Ok(());
        }
        // G38.x
        let tripped = if planar {
            self.z = z;
            self.g.probe_to(px, py, c)
        } else {
            self.z = z;
            false
        };
        let (wx, wy, wc) = self.work();
        self.numbered.insert(5070, bool_f(tripped));
        for (k, v) in [
            (5061, wx),
            (5062, wy),
            (5063, self.z),
            (5064, 0.0),
            (5065, 0.0),
            (5066, wc),
        ] {
            self.numbered.insert(k, v);
        }
        let must = (mode - 38.2).abs() < 1e-9 || (mode - 38.4).abs() < 1e-9;
        if must && !tripped {
            return Err(self.error(
                line,
                col,
                "G38.2/G38.4 probe move finished without the probe tripping",
            ));
        }
        Ok(())
    }
}

/// Reads and parses a program file.
pub fn load_program(path: &Path) -> Result<Program> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    Program::parse(&path.display().to_string(), &text)
}

/// Parses the CSV transition log of a run (the `LOG` lines or the direct trace): rows of
/// numbers after the header.
pub fn parse_trace(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter_map(|l| {
            let r: std::result::Result<Vec<f64>, _> =
                l.split(',').map(|f| f.trim().parse::<f64>()).collect();
            r.ok().filter(|v| !v.is_empty())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expressions_follow_linuxcnc_precedence() {
        let p = Program::parse(
            "t.ngc",
            "#<a> = [1 + 2 * 3 ** 2 EQ 19 AND 1]\n#<b> = [COS[60] + ATAN[1]/[1] - ABS[-2]]\n",
        )
        .unwrap();
        let part = crate::part::Polygon::new(vec![
            nalgebra::Vector2::new(0.0, 0.0),
            nalgebra::Vector2::new(0.01, 0.0),
            nalgebra::Vector2::new(0.0, 0.01),
        ])
        .unwrap();
        let cfg = super::super::parallel_jaw::GripperConfig::default();
        let mut g = Gripper::new(
            &part,
            1000.0,
            cfg.clone(),
            super::super::parallel_jaw::home(&cfg),
        );
        let r = run_program(&p, &mut g, &IoMap::default(), (0.0, 0.0)).unwrap();
        let get = |n: &str| r.parameters.iter().find(|p| p.0 == n).unwrap().1;
        assert_eq!(get("a"), 1.0);
        assert!((get("b") - (0.5 + 45.0 - 2.0)).abs() < 1e-12);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = Program::parse("t.ngc", "G21\nG0 X1 U2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2, column 7"), "{e}");
        let e = Program::parse("t.ngc", "o100 while [1]\nG0 X1\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 1, column 1") && e.contains("never closed"),
            "{e}"
        );
        let e = Program::parse("t.ngc", "o1 if [1]\no2 endif\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}
