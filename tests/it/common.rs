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
