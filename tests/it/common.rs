//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the `clampwise` binary with `args` in `dir` (the repository root when `None`).
pub fn clampwise(args: &[&str], dir: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_clampwise"));
    c.args(args);
    c.current_dir(dir.map(Path::to_path_buf).unwrap_or_else(root));
    c.output().expect("run clampwise")
}

/// stdout of a run as a string.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// stderr of a run as a string.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// True when `CLAMPWISE_REQUIRE_EXTERNAL=1`: a missing external checker must fail the test.
pub fn external_required() -> bool {
    std::env::var("CLAMPWISE_REQUIRE_EXTERNAL").is_ok_and(|v| v == "1")
}

/// Skips (returns false, printing why) or panics (under `CLAMPWISE_REQUIRE_EXTERNAL=1`)
/// when an external tool is missing; returns true when it is there.
pub fn have_external(what: &str, available: bool) -> bool {
    if available {
        return true;
    }
    if external_required() {
        panic!("{what} is required (CLAMPWISE_REQUIRE_EXTERNAL=1) but was not found");
    }
    eprintln!(
        "SKIPPED: {what} not found; install it or set CLAMPWISE_REQUIRE_EXTERNAL=1 to require it"
    );
    false
}

/// Checks a USD stage with Pixar's `usd-core`: it opens with `upAxis = "Z"`, every
/// validator of `pxr.UsdValidation` passes and every mesh passes
/// `UsdGeom.Mesh.ValidateTopology`. `extra` is more Python run on the open `stage` (its
/// own asserts and prints). Returns the script's output (it prints `meshes N errors 0`),
/// or `None` when `usd-core` is missing and not required (the test then skips).
pub fn usd_validate(path: &Path, extra: &str) -> Option<String> {
    let have = Command::new("python3")
        .args(["-c", "from pxr import Usd, UsdGeom, UsdValidation"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have_external("usd-core (pip install usd-core)", have) {
        return None;
    }
    let script = format!(
        r#"
import sys
from pxr import Usd, UsdGeom, UsdValidation
stage = Usd.Stage.Open(sys.argv[1])
assert stage, "stage did not open"
assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
reg = UsdValidation.ValidationRegistry()
ctx = UsdValidation.ValidationContext(reg.GetOrLoadAllValidators())
errors = ctx.Validate(stage)
for e in errors:
    print("VALIDATION:", e.GetMessage())
meshes = 0
for prim in stage.Traverse():
    if prim.IsA(UsdGeom.Mesh):
        m = UsdGeom.Mesh(prim)
        ok, why = UsdGeom.Mesh.ValidateTopology(m.GetFaceVertexIndicesAttr().Get(),
            m.GetFaceVertexCountsAttr().Get(), len(m.GetPointsAttr().Get()))
        if not ok:
            print("TOPOLOGY:", prim.GetPath(), why)
        meshes += 1
print("meshes", meshes, "errors", len(errors))
{extra}
"#
    );
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
        .expect("python3");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    assert!(
        !text.contains("VALIDATION:") && !text.contains("TOPOLOGY:"),
        "{text}"
    );
    assert!(text.contains("errors 0"), "{text}");
    Some(text)
}

/// The files of a folder (not its subfolders) by name, with their bytes.
pub fn folder_bytes(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .expect("read folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_file())
        .map(|p| {
            let name = p.file_name().expect("name").to_string_lossy().into_owned();
            (name, std::fs::read(&p).expect("read file"))
        })
        .collect()
}

/// Replaces the files of `dir` (created when missing) by `files`.
pub fn put_folder(dir: &Path, files: &std::collections::BTreeMap<String, Vec<u8>>) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).expect("make folder");
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).expect("write file");
    }
}

/// Copies the files of folder `src` (not its subfolders) into `dst` (created).
pub fn copy_files(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).expect("mkdir");
    for e in std::fs::read_dir(src).expect("source folder") {
        let e = e.expect("entry");
        if e.path().is_file() {
            std::fs::copy(e.path(), dst.join(e.file_name())).expect("copy");
        }
    }
}

/// A copy of an example folder (its job and files, no outputs) in a temp dir, and the
/// copy's job file.
pub fn copy_example(name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    let dst = dir.path().join(name);
    copy_files(&root().join("examples").join(name), &dst);
    (dir, dst.join("job.toml"))
}
