//! Replay and report commands: `export`, `inspect`, `bench`, `report accuracy`.

use anyhow::{bail, Context, Result};
use detailflow::io::json::Json;
use std::path::PathBuf;
use std::time::Instant;

pub fn export(dump: PathBuf, out: PathBuf, format: &str, frame: Option<u64>) -> Result<()> {
    use detailflow::io::export::{export, Format};
    let format = match format {
        "vti" => Format::Vti,
        "obj" => Format::Obj,
        "ply" => Format::Ply,
        "vtu" => Format::Vtu,
        other => bail!(
            "unknown export format `{other}`: use `vti` (lattice fields), `obj` (liquid surface), `ply` (particles or \
             tracers as points) or `vtu` (particles)"
        ),
    };
    let frames = frame.map(|f| vec![f]);
    let (written, damage) = export(&dump, &out, format, frames.as_deref())?;
    println!("wrote {} file(s) to {}", written.len(), out.display());
    if let Some(d) = damage {
        bail!("{d}");
    }
    Ok(())
}

pub fn inspect(dump: PathBuf, frame: Option<u64>, field: Option<String>, json: bool, csv: bool) -> Result<()> {
    use detailflow::io::dump::inspect::{OutputFormat, Query};
    let format = match (json, csv) {
        (true, _) => OutputFormat::Json,
        (_, true) => OutputFormat::Csv,
        _ => OutputFormat::Text,
    };
    let q = Query { frame, field, format };
    let damage = detailflow::io::dump::inspect::inspect(&dump, &q, &mut std::io::stdout().lock())?;
    if let Some(d) = damage {
        bail!("{d}");
    }
    Ok(())
}

pub fn bench(case: Option<String>, quick: bool, threads: Option<usize>, json: bool) -> Result<()> {
    let opts = detailflow::bench::Options { case, quick, threads };
    let records = detailflow::bench::run(&opts, &mut |line| eprintln!("{line}"))?;
    if json {
        println!("{}", Json::Arr(records));
    } else {
        print!("{}", detailflow::bench::table(&records));
    }
    Ok(())
}

pub fn report_accuracy(quick: bool, out: PathBuf, threads: usize, case: Option<String>) -> Result<()> {
    use detailflow::report;
    if threads == 0 {
        bail!("--threads must be at least 1");
    }
    let opts = report::Options {
        quick,
        threads,
        cases: case.into_iter().collect(),
    };
    // refuse unknown names and an unusable folder before anything runs
    report::select(&opts.cases)?;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let t0 = Instant::now();
    let rows = report::run_accuracy(&opts, &mut |line| eprintln!("{line}"))?;
    let written = report::write_report(&out, &opts, &rows)?;
    let failed = rows.iter().filter(|r| !r.error.is_finite()).count();
    println!(
        "{} runs in {:.1} s{}",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        if failed > 0 {
            format!(", {failed} stopped (see their notes)")
        } else {
            String::new()
        }
    );
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
