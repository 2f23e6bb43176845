//! Evaluates the rigid-body dynamics of a robot description, for comparisons with other
//! implementations (tests/python/test_rigid_body_pinocchio.py).
//!
//! ```text
//! rigid_body_eval info SOURCE [OPTIONS]   dof, gravity, armature, friction, effort
//! rigid_body_eval urdf SOURCE [OPTIONS]   the description written as URDF
//! rigid_body_eval tool SOURCE [OPTIONS]   the tool frame's name
//! rigid_body_eval eval SOURCE [OPTIONS]   reads lines "q dq ddq tau" (4N numbers) on stdin,
//!                                         prints per line: M (N², row-major), C (N²), G,
//!                                         RNEA(q, dq, ddq), ABA(q, dq, tau)
//! rigid_body_eval fk SOURCE [OPTIONS]     reads lines "q" (N numbers) on stdin, prints per
//!                                         line the tool frame's position (3), rotation (9,
//!                                         row-major) and Jacobian (6×N, row-major)
//! SOURCE: a .urdf or .dh file, or builtin:NAME (puma560, panda, ur5, two_link)
//! OPTIONS: --armature a1,a2,...   --gravity gx,gy,gz
//!          --tool x,y,z,roll,pitch,yaw   (the tool frame's placement in the last body)
//! ```
//! Numbers are printed in shortest round-trip form.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use astsmc_fmu::dynamics::rigid_body::{Chain, Workspace};
use astsmc_fmu::robots::{self, Builtin, RobotDescription};
use nalgebra::SVector;

fn load(args: &[String]) -> Result<RobotDescription, String> {
    let src = args.first().ok_or("no SOURCE")?;
    let mut d = if let Some(name) = src.strip_prefix("builtin:") {
        Builtin::from_name(name)
            .ok_or_else(|| format!("no builtin robot {name}"))?
            .description()
            .map_err(|e| e.to_string())?
    } else {
        let text = std::fs::read_to_string(src).map_err(|e| format!("{src}: {e}"))?;
        if src.ends_with(".urdf") {
            robots::from_urdf_str(&text)
        } else {
            robots::from_dh_str(&text)
        }
        .map_err(|e| format!("{src}: {e}"))?
    };
    let mut rest = args[1..].iter();
    while let Some(opt) = rest.next() {
        let val = rest.next().ok_or_else(|| format!("{opt} needs a value"))?;
        let nums: Vec<f64> = val
            .split(',')
            .map(|s| s.parse::<f64>().map_err(|e| format!("{opt}: {e}")))
            .collect::<Result<_, _>>()?;
        match opt.as_str() {
            "--armature" => d = d.with_armature(&nums).map_err(|e| e.to_string())?,
            "--gravity" if nums.len() == 3 => d.gravity = nalgebra::Vector3::from_row_slice(&nums),
            "--tool" if nums.len() == 6 => {
                d.tool.placement = astsmc_fmu::dynamics::rigid_body::Se3::from_xyz_rpy(
                    [nums[0], nums[1], nums[2]],
                    [nums[3], nums[4], nums[5]],
                )
            }
            _ => return Err(format!("bad option {opt}")),
        }
    }
    Ok(d)
}

fn join(v: impl IntoIterator<Item = f64>) -> String {
    v.into_iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn eval<const N: usize>(d: &RobotDescription) -> Result<(), String> {
    let chain: Chain<N> = d.chain().map_err(|e| e.to_string())?;
    let mut ws = Workspace::<N>::default();
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| e.to_string())?;
        let x: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse::<f64>().map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?;
        if x.len() != 4 * N {
            return Err(format!("expected {} numbers, got {}", 4 * N, x.len()));
        }
        let q = SVector::<f64, N>::from_column_slice(&x[0..N]);
        let dq = SVector::<f64, N>::from_column_slice(&x[N..2 * N]);
        let ddq = SVector::<f64, N>::from_column_slice(&x[2 * N..3 * N]);
        let tau = SVector::<f64, N>::from_column_slice(&x[3 * N..4 * N]);
        let t = chain.terms_with(&mut ws, &q, &dq);
        let id = chain.rnea(&mut ws, &q, &dq, &ddq);
        let fd = chain
            .aba(&mut ws, &q, &dq, &tau)
            .unwrap_or(SVector::from_element(f64::NAN));
        let row_major =
            |m: &nalgebra::SMatrix<f64, N, N>| m.transpose().iter().copied().collect::<Vec<_>>();
        writeln!(
            out,
            "{} {} {} {} {}",
            join(row_major(&t.m)),
            join(row_major(&t.c)),
            join(t.g.iter().copied()),
            join(id.iter().copied()),
            join(fd.iter().copied())
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn fk<const N: usize>(d: &RobotDescription) -> Result<(), String> {
    let chain: Chain<N> = d.chain().map_err(|e| e.to_string())?;
    let mut ws = Workspace::<N>::default();
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| e.to_string())?;
        let x: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse::<f64>().map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?;
        if x.len() != N {
            return Err(format!("expected {N} numbers, got {}", x.len()));
        }
        let q = SVector::<f64, N>::from_column_slice(&x);
        let (pose, j) = chain.tool_jacobian(&mut ws, &q, &d.tool.placement);
        writeln!(
            out,
            "{} {} {}",
            join(pose.trans.iter().copied()),
            join(pose.rot.transpose().iter().copied()),
            join(j.transpose().iter().copied())
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

macro_rules! dispatch {
    ($f:ident, $d:expr, $($n:literal)*) => {
        match $d.dof() {
            $($n => $f::<$n>($d),)*
            n => Err(format!("{n} joints: this tool handles 1 to 16")),
        }
    };
}

fn run(args: &[String]) -> Result<(), String> {
    let cmd = args
        .first()
        .ok_or("usage: rigid_body_eval info|urdf|tool|eval|fk SOURCE [OPTIONS]")?;
    let d = load(&args[1..])?;
    match cmd.as_str() {
        "info" => {
            let links = d.joints.iter().map(|j| j.link);
            println!("dof {}", d.dof());
            println!("gravity {}", join(d.gravity.iter().copied()));
            println!("armature {}", join(links.clone().map(|l| l.armature)));
            println!("viscous {}", join(links.clone().map(|l| l.viscous)));
            println!("coulomb {}", join(links.clone().map(|l| l.coulomb)));
            println!("effort {}", join(links.map(|l| l.effort_limit)));
            Ok(())
        }
        "tool" => {
            println!("{}", d.tool.name);
            Ok(())
        }
        "urdf" => {
            print!("{}", robots::to_urdf_string(&d));
            Ok(())
        }
        "eval" => dispatch!(eval, &d, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
        "fk" => dispatch!(fk, &d, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
        other => Err(format!("unknown command {other}")),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rigid_body_eval: {e}");
            ExitCode::FAILURE
        }
    }
}
