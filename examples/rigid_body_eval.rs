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
//! rigid_body_eval derivatives SOURCE [OPTIONS]
//!                                         reads lines "q dq tau" (3N numbers), prints per
//!                                         line the plant's q̈ (friction included), ∂q̈/∂q
//!                                         (N², row-major), ∂q̈/∂q̇ (N²), M⁻¹ (N²)
//! rigid_body_eval crba SOURCE [OPTIONS]   reads lines "q" (N numbers) on stdin, prints per
//!                                         line M (N², row-major) of the standalone CRBA
//!                                         (`Chain::crba`; `eval`'s M is `terms_with`'s)
//! rigid_body_eval fk SOURCE [OPTIONS]     reads lines "q" (N numbers) on stdin, prints per
//!                                         line the tool frame's position (3), rotation (9,
//!                                         row-major) and Jacobian (6×N, row-major)
//! SOURCE: a .urdf or .dh file, or builtin:NAME (puma560, panda, ur5, two_link)
//! OPTIONS: --armature a1,a2,...   --gravity gx,gy,gz
//!          --viscous b1,b2,...    --coulomb f1,f2,...   (the friction, default the source's)
//!          --coulomb-velocity v_s (rad/s, the plant's tanh scale; default 0.1, 0 for sign)
//!          --tool x,y,z,roll,pitch,yaw   (the tool frame's placement in the last body)
//!          --base LINK   --tip LINK   --branches merge|drop   (a URDF's chain)
//! ```
//! Numbers are printed in shortest round-trip form.

use std::io::Write;
use std::process::ExitCode;

use astsmc_fmu::dynamics::rigid_body::{Chain, DerivativesWorkspace, Workspace};
use astsmc_fmu::plant::robot::COULOMB_VELOCITY_DEFAULT;
use astsmc_fmu::robots::{self, Branches, Builtin, RobotDescription, UrdfOptions};
use nalgebra::SVector;

fn load(args: &[String]) -> Result<RobotDescription, String> {
    let src = args.first().ok_or("no SOURCE")?;
    let mut urdf = UrdfOptions::default();
    let mut numeric: Vec<(&str, Vec<f64>)> = Vec::new();
    let mut rest = args[1..].iter();
    while let Some(opt) = rest.next() {
        let val = rest.next().ok_or_else(|| format!("{opt} needs a value"))?;
        match opt.as_str() {
            "--base" => urdf.base = Some(val.clone()),
            "--tip" => urdf.tip = Some(val.clone()),
            "--branches" => {
                urdf.branches = Branches::from_name(val).ok_or("--branches is merge or drop")?
            }
            _ => numeric.push((
                opt,
                val.split(',')
                    .map(|s| s.parse::<f64>().map_err(|e| format!("{opt}: {e}")))
                    .collect::<Result<_, _>>()?,
            )),
        }
    }
    let mut d = if let Some(name) = src.strip_prefix("builtin:") {
        Builtin::from_name(name)
            .ok_or_else(|| format!("no builtin robot {name}"))?
            .description()
            .map_err(|e| e.to_string())?
    } else {
        let text = std::fs::read_to_string(src).map_err(|e| format!("{src}: {e}"))?;
        if src.ends_with(".urdf") {
            robots::from_urdf_str_with(&text, &urdf)
        } else {
            robots::from_dh_str(&text)
        }
        .map_err(|e| format!("{src}: {e}"))?
    };
    for (opt, nums) in numeric {
        match opt {
            "--armature" => d = d.with_armature(&nums).map_err(|e| e.to_string())?,
            "--gravity" if nums.len() == 3 => d.gravity = nalgebra::Vector3::from_row_slice(&nums),
            "--viscous" | "--coulomb" if nums.len() == d.dof() => {
                for (j, &x) in d.joints.iter_mut().zip(&nums) {
                    if opt == "--viscous" {
                        j.link.viscous = x;
                    } else {
                        j.link.coulomb = x;
                    }
                }
            }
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

/// The numbers of each line on stdin, `count` a line.
fn lines(count: usize) -> impl Iterator<Item = Result<Vec<f64>, String>> {
    std::io::stdin().lines().map(move |line| {
        let line = line.map_err(|e| e.to_string())?;
        let x: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse::<f64>().map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?;
        if x.len() != count {
            return Err(format!("expected {count} numbers, got {}", x.len()));
        }
        Ok(x)
    })
}

fn row_major<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>) -> Vec<f64> {
    m.transpose().iter().copied().collect()
}

fn derivatives<const N: usize>(d: &RobotDescription, v_s: f64) -> Result<(), String> {
    let chain: Chain<N> = d.chain().map_err(|e| e.to_string())?;
    let mut ws = DerivativesWorkspace::<N>::default();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for x in lines(3 * N) {
        let x = x?;
        let q = SVector::<f64, N>::from_column_slice(&x[0..N]);
        let dq = SVector::<f64, N>::from_column_slice(&x[N..2 * N]);
        let tau = SVector::<f64, N>::from_column_slice(&x[2 * N..3 * N]);
        let r = chain.aba_derivatives(&mut ws, &q, &dq, &tau, v_s);
        writeln!(
            out,
            "{} {} {} {}",
            join(r.ddq.iter().copied()),
            join(row_major(&r.ddq_dq)),
            join(row_major(&r.ddq_ddq)),
            join(row_major(&r.minv))
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn eval<const N: usize>(d: &RobotDescription, _: f64) -> Result<(), String> {
    let chain: Chain<N> = d.chain().map_err(|e| e.to_string())?;
    let mut ws = Workspace::<N>::default();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for x in lines(4 * N) {
        let x = x?;
        let q = SVector::<f64, N>::from_column_slice(&x[0..N]);
        let dq = SVector::<f64, N>::from_column_slice(&x[N..2 * N]);
        let ddq = SVector::<f64, N>::from_column_slice(&x[2 * N..3 * N]);
        let tau = SVector::<f64, N>::from_column_slice(&x[3 * N..4 * N]);
        let t = chain.terms_with(&mut ws, &q, &dq);
        let id = chain.rnea(&mut ws, &q, &dq, &ddq);
        let fd = chain
            .aba(&mut ws, &q, &dq, &tau)
            .unwrap_or(SVector::from_element(f64::NAN));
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

fn crba<const N: usize>(d: &RobotDescription, _: f64) -> Result<(), String> {
    let chain: Chain<N> = d.chain().map_err(|e| e.to_string())?;
    let mut ws = Workspace::<N>::default();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for x in lines(N) {
        let q = SVector::<f64, N>::from_column_slice(&x?);
        writeln!(out, "{}", join(row_major(&chain.crba(&mut ws, &q))))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn fk<const N: usize>(d: &RobotDescription, _: f64) -> Result<(), String> {
    let chain: Chain<N> = d.chain().map_err(|e| e.to_string())?;
    let mut ws = Workspace::<N>::default();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for x in lines(N) {
        let q = SVector::<f64, N>::from_column_slice(&x?);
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
    ($f:ident, $d:expr, $v_s:expr, $($n:literal)*) => {
        match $d.dof() {
            $($n => $f::<$n>($d, $v_s),)*
            n => Err(format!("{n} joints: this tool handles 1 to 16")),
        }
    };
}

fn run(args: &[String]) -> Result<(), String> {
    let cmd = args
        .first()
        .ok_or("usage: rigid_body_eval info|urdf|tool|eval|crba|derivatives|fk SOURCE [OPTIONS]")?;
    // --coulomb-velocity is the plant's, not the description's.
    let mut rest = args[1..].to_vec();
    let mut v_s = COULOMB_VELOCITY_DEFAULT;
    if let Some(k) = rest.iter().position(|a| a == "--coulomb-velocity") {
        let val = rest.get(k + 1).ok_or("--coulomb-velocity needs a value")?;
        v_s = val
            .parse::<f64>()
            .map_err(|e| format!("--coulomb-velocity: {e}"))?;
        rest.drain(k..k + 2);
    }
    let d = load(&rest)?;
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
        "eval" => dispatch!(eval, &d, v_s, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
        "derivatives" => dispatch!(derivatives, &d, v_s, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
        "crba" => dispatch!(crba, &d, v_s, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
        "fk" => dispatch!(fk, &d, v_s, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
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
