//! Writes what an FMU archive holds besides its binary, from the models' declarations:
//! `fmu-meta list` prints the model identifiers; `fmu-meta xml ID` and `fmu-meta html ID`
//! print the `modelDescription.xml` and `documentation/index.html` of model ID.

use std::process::ExitCode;

use astsmc_fmu::fmi::xml;
use astsmc_fmu::models::{MODELS, find_by_identifier};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: fmu-meta list | xml MODEL | html MODEL";
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["list"] => {
            for m in MODELS {
                println!("{}", m.identifier);
            }
            ExitCode::SUCCESS
        }
        [kind @ ("xml" | "html"), id] => {
            let Some(m) = find_by_identifier(id) else {
                eprintln!("fmu-meta: no model called {id}");
                return ExitCode::FAILURE;
            };
            let text = if *kind == "xml" {
                match xml::model_description(m) {
                    Ok(t) => t,
                    Err(e) => {
                        eprintln!("fmu-meta: {e}");
                        return ExitCode::FAILURE;
                    }
                }
            } else {
                xml::documentation_html(m)
            };
            print!("{text}");
            ExitCode::SUCCESS
        }
        _ => {
            eprintln!("{usage}");
            ExitCode::FAILURE
        }
    }
}
