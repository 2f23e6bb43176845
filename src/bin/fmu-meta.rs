//! Writes what an FMU archive holds besides its binary, from the models' declarations, and
//! packages archives: `fmu-meta list` prints the built-in model identifiers, `fmu-meta
//! families` the families of described models; `fmu-meta xml ID` and
//! `fmu-meta html ID` print the `modelDescription.xml` and `documentation/index.html` of model
//! ID; `fmu-meta xml --resources DIR` and `fmu-meta html --resources DIR` do the same for the
//! described model whose resources folder is DIR (the same loader an instance runs, so the
//! XML agrees with what the binary builds); `fmu-meta xml3`, `html3` and `terminals` (with ID or
//! `--resources DIR`) print the FMI 3.0 `modelDescription.xml`, documentation page and
//! `terminalsAndIcons/terminalsAndIcons.xml`; `fmu-meta package DIR OUT` zips the staging
//! folder DIR into the archive OUT (an FMU); `fmu-meta check FILE [--base LINK] [--tip LINK]
//! [--branches merge|drop]` reads a robot description as the robot FMUs will and prints its
//! joints' names, one per line, or the reason it is refused as `FILE: message`.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use astsmc_fmu::fmi::registry::ModelInfo;
use astsmc_fmu::fmi::{v2, v3};
use astsmc_fmu::models::{MODELS, REGISTRY, find_by_identifier};
use astsmc_fmu::robots::{self, Branches, MAX_DESCRIPTION_BYTES, UrdfOptions};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: fmu-meta list | families | KIND MODEL | KIND --resources DIR | package DIR OUT | check FILE [--base LINK] [--tip LINK] [--branches merge|drop], where KIND is xml or html (FMI 2.0), xml3, html3 or terminals (FMI 3.0)";
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["families"] => {
            for f in REGISTRY.families {
                println!("{}", f.name);
            }
            ExitCode::SUCCESS
        }
        ["list"] => {
            for m in &MODELS {
                println!("{}", m.identifier);
            }
            ExitCode::SUCCESS
        }
        [
            kind @ ("xml" | "html" | "xml3" | "html3" | "terminals"),
            "--resources",
            dir,
        ] => match REGISTRY.load_described(Path::new(dir)) {
            Ok(d) => print_meta(kind, &d.info),
            Err(e) => {
                eprintln!("fmu-meta: {dir}: {e}");
                ExitCode::FAILURE
            }
        },
        [kind @ ("xml" | "html" | "xml3" | "html3" | "terminals"), id] => {
            let Some(m) = find_by_identifier(id) else {
                eprintln!("fmu-meta: no model called {id}");
                return ExitCode::FAILURE;
            };
            print_meta(kind, &m.info())
        }
        ["check", file, options @ ..] => check(file, options),
        ["package", dir, out] => match package(Path::new(dir), Path::new(out)) {
            Ok(n) => {
                println!("{out}: {n} files");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("fmu-meta: packaging {dir} into {out}: {e}");
                ExitCode::FAILURE
            }
        },
        _ => {
            eprintln!("{usage}");
            ExitCode::FAILURE
        }
    }
}

/// `fmu-meta check`: the description `file` read with the chain options, its size checked
/// before it is read.
fn check(file: &str, options: &[&str]) -> ExitCode {
    match checked_joints(file, options) {
        Ok(names) => {
            for n in names {
                println!("{n}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{file}: {e}");
            ExitCode::FAILURE
        }
    }
}

fn checked_joints(file: &str, options: &[&str]) -> Result<Vec<String>, String> {
    let mut urdf = UrdfOptions::default();
    let mut rest = options.iter();
    while let Some(&opt) = rest.next() {
        let value = rest
            .next()
            .ok_or_else(|| format!("{opt} needs a value"))?
            .to_string();
        match opt {
            "--base" => urdf.base = Some(value),
            "--tip" => urdf.tip = Some(value),
            "--branches" => {
                urdf.branches = Branches::from_name(&value)
                    .ok_or_else(|| format!("--branches {value}: the branches are merge or drop"))?
            }
            _ => return Err(format!("unknown option {opt}")),
        }
    }
    let size = std::fs::metadata(file).map_err(|e| e.to_string())?.len();
    if size > MAX_DESCRIPTION_BYTES as u64 {
        return Err(format!(
            "the description is {size} bytes long; at most {MAX_DESCRIPTION_BYTES} are read"
        ));
    }
    let bytes = std::fs::read(file).map_err(|e| e.to_string())?;
    let text = String::from_utf8(bytes).map_err(|e| {
        format!(
            "the file is not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        )
    })?;
    let d = if file.ends_with(".dh") {
        if urdf != UrdfOptions::default() {
            return Err(
                "--base, --tip and --branches choose a URDF's chain; a DH table is one".into(),
            );
        }
        robots::from_dh_str(&text)
    } else {
        robots::from_urdf_str_with(&text, &urdf)
    }
    .map_err(|e| e.to_string())?;
    Ok(d.joints.into_iter().map(|j| j.name).collect())
}

/// Prints the file `kind` of a model: its FMI 2.0 (`xml`) or FMI 3.0 (`xml3`)
/// `modelDescription.xml`, its documentation page (`html`, `html3`), or its FMI 3.0 terminals.
fn print_meta(kind: &str, m: &ModelInfo) -> ExitCode {
    let text = match kind {
        "xml" => v2::xml::model_description(m),
        "xml3" => v3::xml::model_description(m),
        "html" => Ok(v2::xml::documentation_html(m)),
        "html3" => Ok(v3::xml::documentation_html(m)),
        _ => Ok(v3::xml::terminals_and_icons(m)),
    };
    let text = match text {
        Ok(t) => t,
        Err(e) => {
            eprintln!("fmu-meta: {e}");
            return ExitCode::FAILURE;
        }
    };
    print!("{text}");
    ExitCode::SUCCESS
}

/// Every file below `dir` (relative paths with `/`): each folder's files in name order, then
/// its subfolders in name order, so that the archive's order does not depend on the file
/// system and `modelDescription.xml` comes first.
fn files_below(dir: &Path) -> std::io::Result<Vec<(String, PathBuf)>> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<(String, PathBuf)>) -> std::io::Result<()> {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(d)?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<_, _>>()?;
        entries.sort();
        let (dirs, files): (Vec<_>, Vec<_>) = entries.into_iter().partition(|p| p.is_dir());
        for p in files {
            let rel = p.strip_prefix(root).expect("below the root");
            let name: Vec<_> = rel.iter().map(|c| c.to_string_lossy()).collect();
            out.push((name.join("/"), p));
        }
        for p in dirs {
            walk(root, &p, out)?;
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    Ok(out)
}

/// Zips the files below `dir` into `out` (deflated, fixed timestamps and modes, sorted), so
/// that the same inputs give the same bytes: an FMU rebuilt from unchanged sources is
/// unchanged. Written to `out.tmp` first, so an interrupted run leaves no half archive.
/// Returns the number of files.
fn package(dir: &Path, out: &Path) -> Result<usize, Box<dyn std::error::Error>> {
    use zip::write::SimpleFileOptions;
    let files = files_below(dir)?;
    if files.is_empty() {
        return Err("no files to package".into());
    }
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::from_date_and_time(2024, 1, 1, 0, 0, 0)?)
        .unix_permissions(0o644);
    let tmp = out.with_extension("tmp");
    let mut z = zip::ZipWriter::new(File::create(&tmp)?);
    for (name, path) in &files {
        z.start_file(name.as_str(), opts)?;
        z.write_all(&std::fs::read(path)?)?;
    }
    z.finish()?.sync_all()?;
    std::fs::rename(&tmp, out)?;
    Ok(files.len())
}
