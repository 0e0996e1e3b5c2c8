//! The parsed entity graph of a STEP file: checks that make a bad file fail early and by
//! name (not a STEP file, truncated, wrong schema, a syntax error, a dangling `#` reference),
//! the line of every entity, and typed access to entity parameters.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use ruststep::ast::{EntityInstance, Exchange, Name, Parameter, Record};

use crate::{Error, Result};

/// Schemas (the start of a `FILE_SCHEMA` name, upper case) that are read: AP203
/// (`CONFIG_CONTROL_DESIGN`), AP214 (`AUTOMOTIVE_DESIGN`) and AP242, whose B-rep and
/// assembly entities are the same.
pub const ACCEPTED_SCHEMAS: &[&str] = &[
    "CONFIG_CONTROL_DESIGN",
    "AUTOMOTIVE_DESIGN",
    "AP203",
    "AP214",
    "AP242",
];

/// The parsed file and its index.
pub(crate) struct Graph {
    /// The file, for messages.
    pub file: std::path::PathBuf,
    /// The `FILE_SCHEMA` name.
    pub schema: String,
    /// The parse tree.
    pub exchange: Exchange,
    /// Entity id → (data section, position in it).
    index: HashMap<u64, (usize, usize)>,
    /// Entity id → line of its `#N =`.
    lines: HashMap<u64, usize>,
    /// Record name → ids of the entities that carry it (simple or inside a complex entity).
    by_name: HashMap<String, Vec<u64>>,
}

/// The records of an entity instance: one for a simple entity, several for a complex one.
pub(crate) fn records_of(e: &EntityInstance) -> &[Record] {
    match e {
        EntityInstance::Simple { record, .. } => std::slice::from_ref(record),
        EntityInstance::Complex { subsuper, .. } => &subsuper.0,
    }
}

fn id_of(e: &EntityInstance) -> u64 {
    match e {
        EntityInstance::Simple { id, .. } | EntityInstance::Complex { id, .. } => *id,
    }
}

/// The parameters of a record (a record's parameter is a list).
pub(crate) fn params(r: &Record) -> &[Parameter] {
    match &r.parameter {
        Parameter::List(v) => v,
        other => std::slice::from_ref(other),
    }
}

/// `#N` → N.
pub(crate) fn as_ref(p: &Parameter) -> Option<u64> {
    match p {
        Parameter::Ref(Name::Entity(n)) => Some(*n),
        _ => None,
    }
}

/// A list of `#N` → the Ns (other items skipped).
pub(crate) fn as_refs(p: &Parameter) -> Vec<u64> {
    match p {
        Parameter::List(v) => v.iter().filter_map(as_ref).collect(),
        _ => Vec::new(),
    }
}

/// A string parameter.
pub(crate) fn as_str(p: &Parameter) -> Option<&str> {
    match p {
        Parameter::String(s) => Some(s),
        _ => None,
    }
}

/// A number, also inside a typed parameter such as `LENGTH_MEASURE(25.4)`.
pub(crate) fn as_real(p: &Parameter) -> Option<f64> {
    match p {
        Parameter::Real(x) => Some(*x),
        Parameter::Integer(i) => Some(*i as f64),
        Parameter::Typed { parameter, .. } => as_real(parameter),
        Parameter::List(v) if v.len() == 1 => as_real(&v[0]),
        _ => None,
    }
}

/// A list of numbers (coordinates, direction ratios).
pub(crate) fn as_reals(p: &Parameter) -> Option<Vec<f64>> {
    match p {
        Parameter::List(v) => v.iter().map(as_real).collect(),
        _ => None,
    }
}

/// An enumeration value such as `.MILLI.` → `MILLI`.
pub(crate) fn as_enum(p: &Parameter) -> Option<&str> {
    match p {
        Parameter::Enumeration(s) => Some(s),
        _ => None,
    }
}

fn collect_refs(p: &Parameter, out: &mut Vec<u64>) {
    match p {
        Parameter::Ref(Name::Entity(n)) => out.push(*n),
        Parameter::List(v) => v.iter().for_each(|q| collect_refs(q, out)),
        Parameter::Typed { parameter, .. } => collect_refs(parameter, out),
        _ => {}
    }
}

/// The line (1-based) of every `#N =` that starts a line, and the last line of the file.
fn entity_lines(text: &str) -> (HashMap<u64, usize>, usize) {
    let mut lines = HashMap::new();
    let mut last = 0;
    for (i, line) in text.lines().enumerate() {
        last = i + 1;
        let t = line.trim_start();
        let Some(rest) = t.strip_prefix('#') else {
            continue;
        };
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        if digits.is_empty() || !rest[digits.len()..].trim_start().starts_with('=') {
            continue;
        }
        if let Ok(n) = digits.parse::<u64>() {
            lines.entry(n).or_insert(i + 1);
        }
    }
    (lines, last)
}

/// The statements of the DATA section with the line each starts on (quoted strings and
/// comments respected): used only to locate a syntax error.
fn data_statements(text: &str) -> Vec<(usize, &str)> {
    let Some(start) = text.find("DATA;") else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut i = start + 5;
    let mut line = text[..i].matches('\n').count() + 1;
    let mut begin = i;
    let mut begin_line = line;
    let mut in_str = false;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'\n' {
            line += 1;
        }
        if in_str {
            if c == b'\'' {
                in_str = false;
            }
        } else if c == b'\'' {
            in_str = true;
        } else if c == b'/' && bytes.get(i + 1) == Some(&b'*') {
            if let Some(end) = text[i + 2..].find("*/") {
                line += text[i..i + 2 + end].matches('\n').count();
                i += end + 4;
                continue;
            }
        } else if c == b';' {
            let stmt = &text[begin..=i];
            let lead = stmt.len() - stmt.trim_start().len();
            let lead_lines = stmt[..lead].matches('\n').count();
            if stmt.trim() == "ENDSEC;" {
                break;
            }
            out.push((begin_line + lead_lines, stmt.trim()));
            begin = i + 1;
            begin_line = line;
        }
        i += 1;
    }
    out
}

fn schema_of(file: &Path, text: &str) -> Result<String> {
    let header_end = text.find("ENDSEC;").unwrap_or(text.len());
    let header = &text[..header_end];
    let Some(at) = header.find("FILE_SCHEMA") else {
        return Err(
            Error::input(file, "HEADER", "no FILE_SCHEMA in the header").with_hint(
                "a STEP part file names its schema, e.g. FILE_SCHEMA(('AUTOMOTIVE_DESIGN'))",
            ),
        );
    };
    let line = header[..at].matches('\n').count() + 1;
    let rest = &header[at..];
    let name = rest
        .split('\'')
        .nth(1)
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let upper = name.to_ascii_uppercase();
    if ACCEPTED_SCHEMAS.iter().any(|s| upper.starts_with(s)) {
        Ok(name)
    } else {
        Err(Error::input(
            file,
            format!("line {line}: FILE_SCHEMA"),
            format!("schema `{name}` is not a STEP part schema that clampwise reads"),
        )
        .with_hint(
            "export the part as STEP AP203 (CONFIG_CONTROL_DESIGN), AP214 (AUTOMOTIVE_DESIGN) or AP242",
        ))
    }
}

/// What the STEP reader (ruststep 0.4) panics on instead of reporting, found in the text
/// before it reads it (both by the `step` fuzz target).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ReaderHazard<'a> {
    /// A run of digits whose value exceeds `i64::MAX` (integers and exponents are parsed
    /// with `expect`).
    Overflow(&'a str),
    /// A reference that is not to an entity instance (`#12`): a constant entity name
    /// (`#NAME`) or a value instance name (`@12`, `@NAME`). The reader parses them and then
    /// panics ("ENTITY is only supported now") when a reference resolves to one; no part
    /// file clampwise reads needs them.
    NamedReference(&'a str),
}

/// The first [`ReaderHazard`] outside strings and comments, with its line. Digits after `.`
/// (a real's fraction, read as a float) and after `#` (an entity name, whose overflow the
/// reader reports) are not integers and are skipped.
fn reader_hazard(text: &str) -> Option<(usize, ReaderHazard<'_>)> {
    let b = text.as_bytes();
    let (mut i, mut line) = (0, 1);
    let name_end = |mut k: usize| {
        while k < b.len() && (b[k].is_ascii_alphanumeric() || b[k] == b'_') {
            k += 1;
        }
        k
    };
    while i < b.len() {
        match b[i] {
            b'\n' => line += 1,
            b'\'' => {
                // A string: up to the closing quote ('' inside is two quotes, read as two
                // strings back to back, which skips the same text).
                i += 1;
                while i < b.len() && b[i] != b'\'' {
                    line += usize::from(b[i] == b'\n');
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let end = text[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
                line += text[i..end].bytes().filter(|&c| c == b'\n').count();
                i = end;
                continue;
            }
            b'#' if b
                .get(i + 1)
                .is_some_and(|c| c.is_ascii_alphabetic() || *c == b'_') =>
            {
                let end = name_end(i + 1);
                return Some((line, ReaderHazard::NamedReference(&text[i..end])));
            }
            b'@' => {
                let end = name_end(i + 1);
                return Some((line, ReaderHazard::NamedReference(&text[i..end])));
            }
            c if c.is_ascii_digit() => {
                let start = i;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
                let after_point_or_name = start > 0 && matches!(b[start - 1], b'.' | b'#');
                let digits = &text[start..i];
                if !after_point_or_name && digits.parse::<i64>().is_err() {
                    return Some((line, ReaderHazard::Overflow(digits)));
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// `text` cut to about `n` characters, with its length when cut (for long corrupt runs).
fn shown(text: &str, n: usize) -> String {
    if text.chars().count() > n + 6 {
        let cut: String = text.chars().take(n).collect();
        format!("{cut}… ({} characters)", text.chars().count())
    } else {
        text.to_string()
    }
}

impl Graph {
    /// Parses `text` (the contents of `file`) and runs every structural check.
    pub fn parse(file: &Path, text: &str) -> Result<Graph> {
        let head = text.trim_start_matches('\u{feff}').trim_start();
        if !head.starts_with("ISO-10303-21;") {
            return Err(Error::input(
                file,
                "line 1",
                "not a STEP file: it does not start with ISO-10303-21;",
            )
            .with_hint("give a STEP (ISO 10303-21) file exported from CAD"));
        }
        let (lines, last_line) = entity_lines(text);
        if !text.contains("END-ISO-10303-21;") {
            let last_entity = lines
                .iter()
                .max_by_key(|(_, l)| **l)
                .map(|(id, l)| format!(" (the last entity that starts is #{id} at line {l})"))
                .unwrap_or_default();
            return Err(Error::input(
                file,
                format!("line {last_line}"),
                format!("the file is truncated: it ends without END-ISO-10303-21;{last_entity}"),
            )
            .with_hint("copy or export the file again in full"));
        }
        let schema = schema_of(file, text)?;
        if let Some((line, hazard)) = reader_hazard(text) {
            let (what, hint) = match hazard {
                ReaderHazard::Overflow(digits) => (
                    format!(
                        "the number {} does not fit in a 64-bit integer",
                        shown(digits, 24)
                    ),
                    "the file is corrupt: export it again",
                ),
                ReaderHazard::NamedReference(name) => (
                    format!(
                        "`{}` is a constant or value-instance reference; clampwise reads only references to entity instances (#123)",
                        shown(name, 24)
                    ),
                    "export the part again from CAD (plain AP203/AP214/AP242 entity instances), or repair the corrupt reference",
                ),
            };
            return Err(Error::input(file, format!("line {line}"), what).with_hint(hint));
        }
        let exchange = match ruststep::parser::parse(text) {
            Ok(ex) => ex,
            Err(e) => return Err(Self::syntax_error(file, text, &e.to_string())),
        };
        let mut index = HashMap::new();
        let mut by_name: HashMap<String, Vec<u64>> = HashMap::new();
        for (s, section) in exchange.data.iter().enumerate() {
            for (k, e) in section.entities.iter().enumerate() {
                let id = id_of(e);
                if index.insert(id, (s, k)).is_some() {
                    let place = lines
                        .get(&id)
                        .map(|l| format!("#{id} (line {l})"))
                        .unwrap_or(format!("#{id}"));
                    return Err(Error::input(
                        file,
                        place,
                        format!("entity #{id} is defined twice"),
                    )
                    .with_hint("the file is corrupt: export it again"));
                }
                for r in records_of(e) {
                    by_name.entry(r.name.clone()).or_default().push(id);
                }
            }
        }
        if index.is_empty() {
            return Err(
                Error::input(file, "DATA", "the DATA section has no entities")
                    .with_hint("export the part with its geometry"),
            );
        }
        for ids in by_name.values_mut() {
            ids.sort_unstable();
        }
        let g = Graph {
            file: file.to_path_buf(),
            schema,
            exchange,
            index,
            lines,
            by_name,
        };
        g.check_references()?;
        Ok(g)
    }

    fn syntax_error(file: &Path, text: &str, parser_message: &str) -> Error {
        for (line, stmt) in data_statements(text) {
            if stmt.parse::<EntityInstance>().is_err() {
                let head: String = stmt.chars().take(60).collect();
                return Error::input(
                    file,
                    format!("line {line}"),
                    format!("syntax error in `{head}`"),
                )
                .with_hint("the file is corrupt or not ISO 10303-21: export it again");
            }
        }
        let first = parser_message.lines().next().unwrap_or("").trim();
        Error::input(
            file,
            "",
            format!("cannot be parsed as ISO 10303-21: {first}"),
        )
        .with_hint("the header or the section structure is damaged: export the file again")
    }

    /// Every `#N` that a parameter names must exist.
    fn check_references(&self) -> Result<()> {
        let mut ids: Vec<u64> = self.index.keys().copied().collect();
        ids.sort_unstable();
        let mut refs = Vec::new();
        for id in ids {
            refs.clear();
            for r in self.records(id) {
                collect_refs(&r.parameter, &mut refs);
            }
            if let Some(missing) = refs.iter().find(|n| !self.index.contains_key(n)) {
                return Err(self
                    .error(
                        id,
                        format!("refers to #{missing}, which is not in the file"),
                    )
                    .with_hint("the file is incomplete or corrupt: export it again"));
            }
        }
        Ok(())
    }

    /// The entity with this id.
    pub fn entity(&self, id: u64) -> Option<&EntityInstance> {
        let (s, k) = *self.index.get(&id)?;
        Some(&self.exchange.data[s].entities[k])
    }

    /// The records of entity `id` (empty when it does not exist).
    pub fn records(&self, id: u64) -> &[Record] {
        self.entity(id).map(records_of).unwrap_or(&[])
    }

    /// The parameters of the record `name` of entity `id` (simple or part of a complex one).
    pub fn part(&self, id: u64, name: &str) -> Option<&[Parameter]> {
        self.records(id).iter().find(|r| r.name == name).map(params)
    }

    /// The type name of entity `id`: `ADVANCED_FACE`, or `(A B C)` for a complex entity.
    pub fn type_name(&self, id: u64) -> String {
        let r = self.records(id);
        match r.len() {
            0 => "?".into(),
            1 => r[0].name.clone(),
            _ => format!(
                "({})",
                r.iter()
                    .map(|r| r.name.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
        }
    }

    /// `#12 ADVANCED_FACE (line 40)`.
    pub fn place(&self, id: u64) -> String {
        match self.lines.get(&id) {
            Some(l) => format!("#{id} {} (line {l})", self.type_name(id)),
            None => format!("#{id} {}", self.type_name(id)),
        }
    }

    /// An input error at entity `id`.
    pub fn error(&self, id: u64, message: impl Into<String>) -> Error {
        Error::input(&self.file, self.place(id), message)
    }

    /// Ids (ascending) of the entities that carry a record `name`.
    pub fn ids(&self, name: &str) -> &[u64] {
        self.by_name.get(name).map(Vec::as_slice).unwrap_or(&[])
    }

    /// Ids (ascending) of every entity whose simple record is named `name` or ends in
    /// `suffix`, mapped to their record.
    pub fn ids_with_suffix(&self, suffix: &str) -> BTreeMap<u64, &str> {
        let mut out = BTreeMap::new();
        for (name, ids) in &self.by_name {
            if name.ends_with(suffix) {
                for id in ids {
                    out.insert(*id, name.as_str());
                }
            }
        }
        out
    }

    /// Every entity instance, in file order.
    pub fn instances(&self) -> impl Iterator<Item = &EntityInstance> {
        self.exchange.data.iter().flat_map(|s| s.entities.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\nFILE_NAME('a','',(''),(''),'','','');\nFILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\nENDSEC;\nDATA;\n#1=CARTESIAN_POINT('',(0.,1.,2.));\n#2=VERTEX_POINT('',#1);\nENDSEC;\nEND-ISO-10303-21;\n";

    #[test]
    fn parses_and_indexes_lines() {
        let g = Graph::parse(Path::new("t.step"), TINY).unwrap();
        assert_eq!(g.place(2), "#2 VERTEX_POINT (line 9)");
        assert_eq!(g.ids("CARTESIAN_POINT"), &[1]);
        let p = g.part(1, "CARTESIAN_POINT").unwrap();
        assert_eq!(as_reals(&p[1]).unwrap(), vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn an_integer_past_64_bits_is_found_outside_strings_comments_and_fractions() {
        let big = "99999999999999999999";
        let over = |t: &str| match reader_hazard(t) {
            Some((line, ReaderHazard::Overflow(d))) => Some((line, d.to_string())),
            _ => None,
        };
        assert_eq!(over(&format!("#1=A(1,\n{big});")), Some((2, big.into())));
        assert_eq!(over(&format!("#1=A(1.0E{big});")), Some((1, big.into())));
        assert_eq!(reader_hazard(&format!("#1=A('{big}');")), None);
        assert_eq!(reader_hazard(&format!("/* {big} */#1=A(0.{big});")), None);
        assert_eq!(
            reader_hazard(&format!("#{big}=A(9223372036854775807);")),
            None
        );
        assert_eq!(
            over("#1=A(9223372036854775808);"),
            Some((1, "9223372036854775808".into()))
        );
    }

    #[test]
    fn a_reference_that_is_not_to_an_entity_instance_is_found_outside_strings_and_comments() {
        let named = |t| match reader_hazard(t) {
            Some((line, ReaderHazard::NamedReference(n))) => Some((line, n)),
            _ => None,
        };
        assert_eq!(named("#1=A(#12,\n#DD280,1.);"), Some((2, "#DD280")));
        assert_eq!(named("#1=A(#12,@7);"), Some((1, "@7")));
        assert_eq!(named("#1=A(#12,@NAME);"), Some((1, "@NAME")));
        assert_eq!(named("#1=A(#_X);"), Some((1, "#_X")));
        assert_eq!(reader_hazard("#1=A('#NAME @7',#12);/* #X @y */"), None);
    }

    #[test]
    fn dangling_reference_is_named() {
        let bad = TINY.replace("VERTEX_POINT('',#1)", "VERTEX_POINT('',#7)");
        let e = Graph::parse(Path::new("t.step"), &bad)
            .err()
            .expect("an error")
            .to_string();
        assert!(
            e.contains("#2 VERTEX_POINT (line 9)") && e.contains("#7"),
            "{e}"
        );
    }

    #[test]
    fn truncated_and_wrong_schema_and_syntax() {
        let cut = &TINY[..TINY.find("#2=").unwrap() + 8];
        let e = Graph::parse(Path::new("t.step"), cut)
            .err()
            .expect("an error")
            .to_string();
        assert!(e.contains("truncated") && e.contains("#2"), "{e}");
        let ifc = TINY.replace("AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }", "IFC2X3");
        let e = Graph::parse(Path::new("t.step"), &ifc)
            .err()
            .expect("an error")
            .to_string();
        assert!(e.contains("line 5") && e.contains("IFC2X3"), "{e}");
        let syn = TINY.replace("(0.,1.,2.)", "(0.,1.,2.");
        let e = Graph::parse(Path::new("t.step"), &syn)
            .err()
            .expect("an error")
            .to_string();
        assert!(e.contains("line 8") && e.contains("syntax error"), "{e}");
    }
}
