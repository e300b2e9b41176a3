//! Builds the front end (`web/`) with npm when `web/dist` is missing or older than its
//! sources, and puts what is to be embedded into `$OUT_DIR/web`: the built front end,
//! or — when npm is missing or the build fails — nothing, with a cargo warning and the
//! reason in `BOMI_STUDIO_FRONT_END_MISSING` (empty when built), from which the crate
//! serves a page that says how to build it. The crate builds either way, so a machine
//! without Node still builds the workspace.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

/// Inputs of the front-end build, relative to `web/`.
const INPUTS: [&str; 6] = [
    "src",
    "index.html",
    "participant.html",
    "package.json",
    "package-lock.json",
    "vite.config.js",
];

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let web = manifest.join("../../web");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("web");
    for input in INPUTS {
        println!("cargo:rerun-if-changed={}", web.join(input).display());
    }
    println!("cargo:rerun-if-changed={}", web.join("dist").display());
    println!("cargo:rerun-if-env-changed=BOMI_SKIP_WEB_BUILD");
    let dist = web.join("dist");
    let problem = if !web.join("package.json").exists() {
        Some("web/ is not in this source tree".to_string())
    } else if stale(&web, &dist) && std::env::var_os("BOMI_SKIP_WEB_BUILD").is_none() {
        build(&web).err()
    } else {
        None
    };
    let _ = fs::remove_dir_all(&out);
    fs::create_dir_all(&out).expect("creating $OUT_DIR/web");
    let missing = match problem {
        None if dist.join("index.html").exists() => {
            copy_dir(&dist, &out).expect("copying web/dist into $OUT_DIR/web");
            String::new()
        }
        other => {
            let why = other.unwrap_or_else(|| "web/dist is missing".into());
            println!("cargo:warning=bomi studio: the front end is not built ({why}); the studio will serve a page saying how to build it (cd web && npm ci && npm run build)");
            why
        }
    };
    // One line: a reason with a line break would end the directive.
    let missing = missing.replace(['\n', '\r'], " ");
    println!("cargo:rustc-env=BOMI_STUDIO_FRONT_END_MISSING={missing}");
}

/// The newest modification time under `path` (files, recursively).
fn newest(path: &Path) -> Option<SystemTime> {
    let meta = fs::metadata(path).ok()?;
    if meta.is_file() {
        return meta.modified().ok();
    }
    fs::read_dir(path)
        .ok()?
        .filter_map(|e| e.ok())
        .filter_map(|e| newest(&e.path()))
        .max()
}

/// Whether `dist` is missing or older than any input.
fn stale(web: &Path, dist: &Path) -> bool {
    let Some(built) = newest(&dist.join("index.html")) else {
        return true;
    };
    INPUTS
        .iter()
        .filter_map(|i| newest(&web.join(i)))
        .any(|t| t > built)
}

/// `npm ci` (when `node_modules` is missing) and `npm run build` in `web`.
fn build(web: &Path) -> Result<(), String> {
    let npm = if cfg!(windows) { "npm.cmd" } else { "npm" };
    let run = |args: &[&str]| -> Result<(), String> {
        let status = Command::new(npm)
            .args(args)
            .current_dir(web)
            .status()
            .map_err(|e| format!("npm is not available ({e})"))?;
        if status.success() {
            Ok(())
        } else {
            Err(format!("`npm {}` failed ({status})", args.join(" ")))
        }
    };
    if !web.join("node_modules").exists() {
        run(&["ci", "--no-audit", "--no-fund"])?;
    }
    run(&["run", "build"])
}

fn copy_dir(from: &Path, to: &Path) -> std::io::Result<()> {
    fs::create_dir_all(to)?;
    for entry in fs::read_dir(from)? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_dir(&entry.path(), &target)?;
        } else {
            fs::copy(entry.path(), target)?;
        }
    }
    Ok(())
}
