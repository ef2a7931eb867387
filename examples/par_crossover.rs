//! Where sharing a free-surface step over two threads starts to pay: the
//! built-in T-junction (without control particles) at several resolutions,
//! stepped on one two-thread pool with every stage shared
//! (`Par::sharing_from(0)`), with none shared (`u64::MAX`) and with the
//! default threshold (`par::SHARE_FROM_NS`), alternated in
//! blocks of steps along one trajectory (the results do not depend on it).
//! Prints the per-step stage times of each and the interface / liquid cells.
//!
//! `cargo run --release --example par_crossover -- [RESOLUTION ...]`
//! (default 48 64 80 96; warm-up to 40 % of the scene's 0.8 s).

use detailflow::lbm::LbmSolver;
use detailflow::par::Par;
use detailflow::scene::builtin::{BuiltinScene, Prepared};
use std::time::Instant;

const BLOCK: usize = 20;
const ROUNDS: usize = 8;

fn main() -> Result<(), String> {
    let mut res: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    if res.is_empty() {
        res = vec![48, 64, 80, 96];
    }
    let pool = Par::threads(2).map_err(|e| e.to_string())?;
    let modes = [pool.sharing_from(0), pool.sharing_from(u64::MAX), pool.clone()];
    println!(
        "ms per step, median of {ROUNDS} blocks of {BLOCK} steps: surface sweep bounds step\n\
         res  interface  liquid | shared                  | serial                  | default"
    );
    for r in res {
        let p = Prepared::new(BuiltinScene::TJunction, Some(r), None, 100.0, Some(None))?;
        let steps = p.steps()?;
        let mut lbm = p.solver(&Par::Seq)?;
        let line = pool.install(|| {
            for _ in 0..steps * 2 / 5 {
                lbm.step(&modes[0]);
            }
            // t[round][mode]
            let mut t = [[[0.0f64; 3]; 3]; ROUNDS];
            for round in t.iter_mut() {
                for (m, par) in modes.iter().enumerate() {
                    round[m] = block(&mut lbm, par);
                }
            }
            let med = |m: usize, k: usize| {
                let mut v: Vec<f64> = t
                    .iter()
                    .map(|r| &r[m])
                    .map(|s| if k < 3 { s[k] } else { s.iter().sum() })
                    .collect();
                v.sort_by(f64::total_cmp);
                v[ROUNDS / 2] * 1e3 / BLOCK as f64
            };
            let fs = lbm.free_surface().map_or(0, |f| f.interface_cells());
            let mut line = format!("{r:>3} {fs:>10} {:>7} |", lbm.fluid_cells());
            for m in 0..3 {
                line += &format!(" {:.3} {:.3} {:.3} {:.3} |", med(m, 0), med(m, 1), med(m, 2), med(m, 3));
            }
            line
        });
        println!("{line}");
    }
    Ok(())
}

/// `BLOCK` steps on `par`; seconds spent in the surface, sweep and boundaries.
fn block(lbm: &mut LbmSolver, par: &Par) -> [f64; 3] {
    let mut s = [0.0; 3];
    for _ in 0..BLOCK {
        let t0 = Instant::now();
        lbm.move_surface(par);
        let t1 = Instant::now();
        lbm.stream_collide(par);
        let t2 = Instant::now();
        lbm.complete_boundaries(par);
        let t3 = Instant::now();
        s[0] += (t1 - t0).as_secs_f64();
        s[1] += (t2 - t1).as_secs_f64();
        s[2] += (t3 - t2).as_secs_f64();
    }
    s
}
