//! `clampwise batch`: a batch over 100+ generated parts with broken ones, `--resume`,
//! shards and `--merge`, exit codes, usage errors.

pub(crate) mod gen;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use crate::common::{clampwise, stderr, stdout};

/// The outputs every good job of the template writes.
const JOB_FILES: &[&str] = &[
    "layout.json",
    "layout.svg",
    "layout.usda",
    "report.html",
    "batch.json",
];

fn json_of(o: &std::process::Output) -> serde_json::Value {
    serde_json::from_str(&stdout(o)).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON object ({e}):\n{}\nstderr:\n{}",
            stdout(o),
            stderr(o)
        )
    })
}

/// Parses summary.csv into rows of column → value (RFC 4180 quoting).
fn read_csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).expect("summary.csv");
    let mut records: Vec<Vec<String>> = Vec::new();
    let mut field = String::new();
    let mut rec = Vec::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') => quoted = true,
            (false, ',') => rec.push(std::mem::take(&mut field)),
            (false, '\n') => {
                rec.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut rec));
            }
            (false, c) => field.push(c),
        }
    }
    assert!(
        rec.is_empty() && field.is_empty(),
        "summary.csv ends with a newline"
    );
    let header = records.remove(0);
    assert_eq!(
        header,
        [
            "input",
            "name",
            "status",
            "code",
            "quality",
            "measure",
            "elements",
            "candidates",
            "report",
            "message"
        ]
    );
    records
        .into_iter()
        .map(|r| {
            assert_eq!(r.len(), header.len(), "row {r:?}");
            header.iter().cloned().zip(r).collect()
        })
        .collect()
}

fn mtimes(dir: &Path) -> BTreeMap<PathBuf, SystemTime> {
    let mut m = BTreeMap::new();
    for e in std::fs::read_dir(dir).expect("read out") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            m.extend(mtimes(&p));
        } else {
            let t = std::fs::metadata(&p)
                .and_then(|m| m.modified())
                .expect("mtime");
            m.insert(p, t);
        }
    }
    m
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn batch_of_104_parts_with_broken_ones_then_resume_does_no_work() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let g = gen::generate(tmp.path(), 100, true);
    let out = tmp.path().join("out");
    let t = g.template.to_string_lossy().into_owned();
    let parts = g.parts.to_string_lossy().into_owned();
    let o = out.to_string_lossy().into_owned();
    let args = [
        "batch",
        &parts,
        "--template",
        &t,
        "-o",
        &o,
        "-j",
        "2",
        "--json",
    ];

    let r = clampwise(&args, Some(tmp.path()));
    let j = json_of(&r);
    // Some jobs failed on bad input: exit 2, as documented.
    assert_eq!(r.status.code(), Some(2), "stderr:\n{}", stderr(&r));
    assert_eq!(j["exit_code"], 2);
    assert_eq!(j["jobs"], 104);
    assert_eq!(j["error"], 4);
    assert_eq!(j["planned"], 104);
    assert_eq!(j["resumed"], 0);
    // The progress bar is hidden when stderr is not a terminal.
    assert!(
        !stderr(&r).contains('\u{1b}') && !stderr(&r).contains(" jobs,"),
        "progress drawn off a terminal:\n{}",
        stderr(&r)
    );
    // Every failed job is listed on stderr with its input.
    for (p, _) in &g.broken {
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        assert!(stderr(&r).contains(name.as_ref()), "{name} not on stderr");
    }

    let rows = read_csv(&out.join("summary.csv"));
    assert_eq!(rows.len(), 104);
    let inputs: Vec<&String> = rows.iter().map(|r| &r["input"]).collect();
    let mut sorted = inputs.clone();
    sorted.sort();
    assert_eq!(inputs, sorted, "rows sorted by input");
    let by_input: BTreeMap<String, &BTreeMap<String, String>> =
        rows.iter().map(|r| (r["input"].clone(), r)).collect();
    let index = std::fs::read_to_string(out.join("index.html")).expect("index.html");
    assert!(!index.contains("http:") && !index.contains("https:") && !index.contains("src="));
    let mut ok = 0;
    for p in &g.good {
        let row = by_input[&p.to_string_lossy().into_owned()];
        // Good parts are planned: ok, or (rarely, for this cheap search) infeasible.
        match row["status"].as_str() {
            "ok" => {
                ok += 1;
                assert_eq!(row["code"], "0");
            }
            "infeasible" => {
                assert_eq!(row["code"], "1");
                assert!(!row["message"].is_empty(), "{row:?}");
            }
            _ => panic!("good part failed: {row:?}"),
        }
        let q: f64 = match row["quality"].as_str() {
            "" if row["status"] == "infeasible" => 0.0,
            text => text.parse().expect("quality"),
        };
        assert!(q.is_finite() && q >= 0.0, "{row:?}");
        assert_eq!(row["measure"], "ball");
        let elements: usize = row["elements"].parse().expect("elements");
        assert!(row["candidates"].parse::<usize>().expect("candidates") >= elements);
        let dir = out.join(&row["name"]);
        for f in JOB_FILES {
            assert!(dir.join(f).is_file(), "{} missing", dir.join(f).display());
        }
        // The row's figures are those of the job's layout.json.
        let layout: serde_json::Value =
            serde_json::from_slice(&read(&dir.join("layout.json"))).expect("layout.json");
        assert_eq!(layout["status"], row["status"].as_str());
        if q > 0.0 {
            assert_eq!(layout["quality"]["value"].as_f64(), Some(q));
        }
        assert_eq!(layout["elements"].as_array().map(Vec::len), Some(elements));
        assert_eq!(layout["job"], row["name"].as_str());
        assert_eq!(row["report"], format!("{}/report.html", row["name"]));
        assert!(index.contains(&format!("href=\"{}/report.html\"", row["name"])));
    }
    assert!(ok >= 90, "only {ok} of 100 good parts are ok");
    for (p, what) in &g.broken {
        let row = by_input[&p.to_string_lossy().into_owned()];
        assert_eq!(row["status"], "error", "{what}: {row:?}");
        assert_eq!(row["code"], "2", "{what}: {row:?}");
        assert!(row["quality"].is_empty() && row["report"].is_empty());
        let file = p.file_name().unwrap_or_default().to_string_lossy();
        assert!(row["message"].contains(file.as_ref()), "{what}: {row:?}");
        let m = row["message"].to_lowercase();
        let expect = match *what {
            "NaN coordinate" => "nan",
            "truncated" => "truncated",
            "empty" => "0 bytes",
            _ => "watertight",
        };
        assert!(m.contains(expect), "{what}: {}", row["message"]);
        assert!(!out.join(&row["name"]).join("batch.json").exists());
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&read(&out.join("summary.json"))).expect("summary.json");
    assert_eq!(summary["format"], "clampwise.batch/1");
    assert_eq!(summary["ok"], ok);
    assert_eq!(summary["error"], 4);
    assert_eq!(summary["rows"].as_array().map(Vec::len), Some(104));

    // Rerun with --resume: nothing good is planned again, nothing is rewritten.
    let before = mtimes(&out);
    let files: Vec<PathBuf> = ["summary.csv", "summary.json", "index.html"]
        .iter()
        .map(|f| out.join(f))
        .collect();
    let bytes: Vec<Vec<u8>> = files.iter().map(|f| read(f)).collect();
    let mut resume_args = args.to_vec();
    resume_args.push("--resume");
    let r2 = clampwise(&resume_args, Some(tmp.path()));
    let j2 = json_of(&r2);
    assert_eq!(r2.status.code(), Some(2));
    assert_eq!(j2["resumed"], 100, "{j2}");
    // Only the failed jobs (which have no outputs) are tried again.
    assert_eq!(j2["planned"], 4, "{j2}");
    let after = mtimes(&out);
    for (p, t) in &before {
        let rel = p.strip_prefix(&out).unwrap_or(p);
        let top = rel.components().count() == 1;
        if !top {
            assert_eq!(after.get(p), Some(t), "{} was rewritten", p.display());
        }
    }
    for (f, b) in files.iter().zip(&bytes) {
        assert_eq!(&read(f), b, "{} changed on resume", f.display());
    }

    // A changed part is planned again on resume, the others are not.
    let changed = &g.good[0];
    std::fs::write(changed, gen::stl_bytes(&gen::box_tris(55.0, 45.0, 12.0))).expect("write");
    let r3 = clampwise(&resume_args, Some(tmp.path()));
    let j3 = json_of(&r3);
    assert_eq!(j3["resumed"], 99, "{j3}");
    assert_eq!(j3["planned"], 5, "{j3}");
}

/// Inputs for the shard test: parts (good and broken), two job documents in folders of
/// their own (one infeasible), and a template whose kit is a file relative to it.
fn shard_inputs(dir: &Path) -> (gen::Generated, PathBuf) {
    let g = gen::generate(dir, 5, true);
    // The template names its kit by a path relative to itself.
    let kits = dir.join("kits");
    std::fs::create_dir_all(&kits).expect("kits");
    std::fs::copy(
        crate::common::root().join("fixtures-lib/system16-metric.toml"),
        kits.join("s16.toml"),
    )
    .expect("kit");
    let text = gen::TEMPLATE.replace("kit = \"system16-metric\"", "kit = \"../kits/s16.toml\"");
    std::fs::write(&g.template, text).expect("template");
    let jobs = dir.join("jobs");
    for (name, text) in [
        ("good", gen::feasible_job("part.stl")),
        ("pins", gen::infeasible_job("part.stl")),
    ] {
        let d = jobs.join(name);
        std::fs::create_dir_all(&d).expect("job dir");
        std::fs::write(
            d.join("part.stl"),
            gen::stl_bytes(&gen::box_tris(70.0, 40.0, 15.0)),
        )
        .expect("part");
        std::fs::write(d.join("job.toml"), text).expect("job");
    }
    (g, jobs)
}

#[test]
fn shards_merged_equal_the_unsharded_run_byte_for_byte() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (g, _) = shard_inputs(tmp.path());
    assert_eq!(g.good.len() + g.broken.len(), 9);
    // Relative paths from the run folder: parts, the template, and two job documents.
    let base = [
        "batch",
        "parts",
        "jobs/good/job.toml",
        "jobs/pins/job.toml",
        "--template",
        "template/job.toml",
        "-j",
        "2",
        "--json",
    ];
    let run = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        clampwise(&a, Some(tmp.path()))
    };
    let full = run(&["-o", "full"]);
    let jf = json_of(&full);
    assert_eq!(full.status.code(), Some(2), "{}", stderr(&full));
    assert_eq!(jf["jobs"], 11);
    assert_eq!(jf["error"], 4);
    assert_eq!(
        jf["ok"].as_u64().unwrap_or(0) + jf["infeasible"].as_u64().unwrap_or(0),
        7
    );
    let rows = read_csv(&tmp.path().join("full/summary.csv"));
    let pins = rows
        .iter()
        .find(|r| r["input"] == "jobs/pins/job.toml")
        .expect("pins row");
    assert_eq!(pins["status"], "infeasible");
    assert_eq!(pins["code"], "1");
    assert_eq!(pins["name"], "pins");
    assert!(!pins["message"].is_empty());
    assert!(tmp.path().join("full/pins/report.html").is_file());
    let good = rows
        .iter()
        .find(|r| r["input"] == "jobs/good/job.toml")
        .expect("good row");
    assert_eq!(good["status"], "ok");
    assert_eq!(good["name"], "good");
    // The kit came from the file beside the template.
    let layout: serde_json::Value =
        serde_json::from_slice(&read(&tmp.path().join("full/box-000/layout.json")))
            .expect("layout");
    let inputs = layout["inputs"].to_string();
    assert!(inputs.contains("s16.toml"), "{inputs}");

    let mut total = 0;
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let dir = format!("s{i}");
        let r = run(&["--shard", &shard, "-o", &dir]);
        let j = json_of(&r);
        assert_eq!(j["inputs"], 11);
        total += j["jobs"].as_u64().unwrap_or(0);
    }
    assert_eq!(total, 11);
    let merged = clampwise(
        &[
            "batch", "--merge", "s3", "s1", "s2", "-o", "merged", "--json",
        ],
        Some(tmp.path()),
    );
    let jm = json_of(&merged);
    assert_eq!(
        merged.status.code(),
        full.status.code(),
        "{}",
        stderr(&merged)
    );
    assert_eq!(jm["jobs"], 11);
    for f in ["summary.csv", "summary.json", "index.html", "shard.json"] {
        let a = read(&tmp.path().join("full").join(f));
        let b = read(&tmp.path().join("merged").join(f));
        assert!(
            a == b,
            "{f} differs between the unsharded run and the merged shards"
        );
    }
    // The job folders were copied and their outputs are the same bytes.
    for r in &rows {
        for f in ["layout.json", "layout.svg", "report.html", "batch.json"] {
            let a = tmp.path().join("full").join(&r["name"]).join(f);
            let b = tmp.path().join("merged").join(&r["name"]).join(f);
            assert_eq!(a.exists(), b.exists(), "{}", b.display());
            if a.exists() {
                assert!(read(&a) == read(&b), "{} differs", b.display());
            }
        }
    }

    // An incomplete merge is refused.
    let partial = clampwise(
        &["batch", "--merge", "s1", "s2", "-o", "partial"],
        Some(tmp.path()),
    );
    assert_eq!(partial.status.code(), Some(2));
    assert!(stderr(&partial).contains("3/3"), "{}", stderr(&partial));
}

#[test]
fn exit_code_1_when_a_job_is_infeasible_and_none_failed() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (_, jobs) = shard_inputs(tmp.path());
    let j = jobs.to_string_lossy().into_owned();
    // A folder of folders expands to nothing: give the job documents.
    let r = clampwise(
        &[
            "batch",
            &format!("{j}/good/job.toml"),
            &format!("{j}/pins/job.toml"),
            "-o",
            "out",
            "-j",
            "1",
        ],
        Some(tmp.path()),
    );
    assert_eq!(r.status.code(), Some(1), "{}\n{}", stdout(&r), stderr(&r));
    assert!(
        stdout(&r).contains("1 ok, 1 infeasible, 0 error(s)"),
        "{}",
        stdout(&r)
    );
    let rows = read_csv(&tmp.path().join("out/summary.csv"));
    assert_eq!(rows.len(), 2);
    // Only the good job: exit 0.
    let r = clampwise(
        &["batch", &format!("{j}/good/job.toml"), "-o", "out0"],
        Some(tmp.path()),
    );
    assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
}

#[test]
fn usage_errors_exit_2_and_run_nothing() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let g = gen::generate(tmp.path(), 2, false);
    let parts = g.parts.to_string_lossy().into_owned();
    let t = g.template.to_string_lossy().into_owned();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["batch", &parts, "-o", "o1"], "--template"),
        (
            vec![
                "batch",
                &parts,
                "--template",
                &t,
                "--shard",
                "4/3",
                "-o",
                "o2",
            ],
            "shard",
        ),
        (
            vec![
                "batch",
                &parts,
                "--template",
                &t,
                "--shard",
                "0/3",
                "-o",
                "o3",
            ],
            "shard",
        ),
        (
            vec!["batch", "no-such-folder", "-o", "o4"],
            "no-such-folder",
        ),
        (
            vec!["batch", &parts, "--template", &t, "-j", "0", "-o", "o5"],
            "-j 0",
        ),
        (vec!["batch", "--merge", &parts, "-o", "o6"], "shard.json"),
        (
            vec!["batch", &parts, "--template", "missing.toml", "-o", "o7"],
            "missing.toml",
        ),
    ];
    for (args, says) in cases {
        let r = clampwise(&args, Some(tmp.path()));
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(says), "{args:?}: {}", stderr(&r));
        assert!(
            !tmp.path()
                .join(args[args.len() - 1])
                .join("summary.csv")
                .exists(),
            "{args:?} wrote a summary"
        );
    }
    // A template with two parts is refused.
    let two = tmp.path().join("two.toml");
    let text = gen::TEMPLATE.replacen(
        "[mechanics]",
        "[[parts]]\nid = \"second\"\nsource = \"x.stl\"\n\n[mechanics]",
        1,
    );
    std::fs::write(&two, text).expect("two");
    let r = clampwise(
        &[
            "batch",
            &parts,
            "--template",
            &two.to_string_lossy(),
            "-o",
            "o8",
        ],
        Some(tmp.path()),
    );
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(
        stderr(&r).contains("exactly one [[parts]]"),
        "{}",
        stderr(&r)
    );
}
