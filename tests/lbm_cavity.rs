//! 2D lid-driven cavity at Re = 100 (`Cavity::two_d`: walls, lid at y = max
//! sliding along +x at lattice speed 0.1, one periodic cell along z, TRT),
//! validated by the u-velocity along the vertical centre line against Ghia,
//! Ghia & Shin 1982 (J. Comput. Phys. 48, 387–411, Table I), read from
//! `data/ghia1982_re100_u.csv`.
//!
//! The three resolutions n = 16, 32, 64 are each run once to steady state and
//! shared by the tests below.

use detailflow::lbm::LbmSolver;
use detailflow::metrics::linf;
use detailflow::par::Par;
use detailflow::scene::Cavity;
use std::sync::OnceLock;

const GHIA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/ghia1982_re100_u.csv");
const RESOLUTIONS: [usize; 3] = [16, 32, 64];
/// Steps between two steady-state checks.
const CHECK_EVERY: u64 = 250;
/// Steady when the centre-line profile u_x/U changes by less than this
/// between checks (the remaining transient is then below ~1e-5 U).
const STEADY: f64 = 1e-6;
/// Step cap: a resolution not steady by then fails the tests.
const MAX_STEPS: u64 = 60_000;

/// Steady centre-line profile of one resolution.
struct Run {
    n: usize,
    /// u_x/U at y' = (y + 0.5)/n, y = 0..n, on the line x' = 1/2.
    u: Vec<f64>,
    steps: u64,
    seconds: f64,
}

impl Run {
    /// The profile with its wall values (u = 0 at y' = 0, u = U at y' = 1) as (y', u/U).
    fn with_walls(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.n as f64;
        let mut y = vec![0.0];
        y.extend((0..self.n).map(|j| (j as f64 + 0.5) / n));
        y.push(1.0);
        let mut u = vec![0.0];
        u.extend(&self.u);
        u.push(1.0);
        (y, u)
    }

    /// Cubic (4-point Lagrange) interpolation of the profile at y'.
    fn at(&self, t: f64) -> f64 {
        let (y, u) = self.with_walls();
        let i = y.iter().position(|&v| v >= t).unwrap_or(y.len() - 1).max(1) - 1; // y[i] <= t <= y[i+1]
        let lo = i.saturating_sub(1).min(y.len() - 4);
        (lo..lo + 4)
            .map(|a| {
                let w: f64 = (lo..lo + 4)
                    .filter(|&b| b != a)
                    .map(|b| (t - y[b]) / (y[a] - y[b]))
                    .product();
                w * u[a]
            })
            .sum()
    }
}

/// u_x/U on the vertical centre line: the mean of columns n/2 − 1 and n/2 for
/// even n (the line x' = (x + 0.5)/n = 1/2 lies between them), column n/2 for odd n.
fn centre_line(s: &LbmSolver, n: usize, lid: f64) -> Vec<f64> {
    (0..n)
        .map(|y| {
            let u = if n % 2 == 0 {
                0.5 * (s.moments(n / 2 - 1, y, 0).u[0] as f64 + s.moments(n / 2, y, 0).u[0] as f64)
            } else {
                s.moments(n / 2, y, 0).u[0] as f64
            };
            u / lid
        })
        .collect()
}

fn run(n: usize) -> Run {
    let cavity = Cavity::two_d(n, 100.0);
    let units = cavity.units().expect("cavity units");
    let lid = units.max_speed;
    let mut s = cavity.solver().expect("cavity solver");
    let par = Par::threads(2).unwrap();
    let start = std::time::Instant::now();
    let mut last = centre_line(&s, n, lid);
    loop {
        for _ in 0..CHECK_EVERY {
            s.step(&par);
        }
        let now = centre_line(&s, n, lid);
        let change = linf(&now, &last);
        last = now;
        if change < STEADY {
            break;
        }
        assert!(
            s.time() < MAX_STEPS,
            "n = {n}: centre line not steady after {} steps (last change {change:.3e} U)",
            s.time()
        );
    }
    assert!(s.first_non_finite().is_none(), "n = {n}: non-finite state");
    let r = Run {
        n,
        u: last,
        steps: s.time(),
        seconds: start.elapsed().as_secs_f64(),
    };
    eprintln!(
        "n = {n}: tau = {:.4}, lid speed {lid}, steady after {} steps ({:.2} s)",
        units.tau, r.steps, r.seconds
    );
    r
}

fn runs() -> &'static [Run] {
    static RUNS: OnceLock<Vec<Run>> = OnceLock::new();
    RUNS.get_or_init(|| RESOLUTIONS.iter().map(|&n| run(n)).collect())
}

/// Ghia's (y, u/U) pairs; lines starting with `#` and the header are skipped.
fn ghia() -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(GHIA).unwrap_or_else(|e| panic!("reading {GHIA}: {e}"));
    let mut rows = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.is_empty() || line.starts_with('#') || line.starts_with("y,") {
            continue;
        }
        let mut it = line
            .split(',')
            .map(|v| v.trim().parse::<f64>().unwrap_or_else(|e| panic!("{line:?}: {e}")));
        let (y, u) = (it.next().unwrap(), it.next().unwrap());
        rows.push((y, u));
    }
    assert_eq!(rows.len(), 17, "Ghia's table has 17 points on the vertical centre line");
    rows
}

#[test]
fn ghia_table_reads() {
    let g = ghia();
    assert_eq!(g[0], (1.0, 1.0));
    assert_eq!(g[16], (0.0, 0.0));
    let (ymin, umin) = g
        .iter()
        .copied()
        .fold((0.0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a });
    assert_eq!((ymin, umin), (0.4531, -0.21090));
}

/// (a) The steady profile is smooth: no grid-scale wiggles.
/// * The second difference of the interior nodes may change sign only where
///   the profile has a genuine inflection. Tolerance: at most 2 sign changes
///   (values below 1e-5 U, round-off and transient level, are not counted).
///   Measured: none at n = 16, 32, 64 (u'' > 0 at every interior node; the
///   inflection below the lid lies between the last node and the wall).
/// * For a smooth profile the second difference is h² u'', so its maximum
///   must fall about fourfold per doubling. Tolerance: at least threefold.
///   Measured max |d2|: 0.127, 0.0357, 0.0092 (ratios 3.6 and 3.9).
#[test]
fn centre_line_is_smooth() {
    let mut maxima = Vec::new();
    for r in runs() {
        let d2: Vec<f64> = r.u.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
        let counted: Vec<f64> = d2.iter().copied().filter(|v| v.abs() > 1e-5).collect();
        let flips = counted.windows(2).filter(|w| w[0].signum() != w[1].signum()).count();
        let max_d2 = d2.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        eprintln!(
            "n = {}: {flips} sign changes of the second difference ({} of {} values counted), max |d2| = {max_d2:.4}",
            r.n,
            counted.len(),
            d2.len()
        );
        assert!(
            flips <= 2,
            "n = {}: second difference of the centre-line profile changes sign {flips} times, tolerance 2 \
             (d2 = {d2:.5?})",
            r.n
        );
        maxima.push((r.n, max_d2));
    }
    for w in maxima.windows(2) {
        let ratio = w[0].1 / w[1].1;
        assert!(
            ratio >= 3.0,
            "max |second difference| falls only {ratio:.2}-fold from n = {} to n = {} (tolerance: at least 3-fold)",
            w[0].0,
            w[1].0
        );
    }
}

/// (b) Grid convergence: compared at the n = 16 nodes y' = (2j + 1)/32, the
/// n = 32 and n = 64 profiles (cubic interpolation, walls included) must
/// differ less than the n = 16 and n = 32 ones, in both the max and the RMS
/// norm. Measured: max 1.59e-2 → 2.66e-3 U (ratio 6.0), RMS 9.08e-3 →
/// 1.76e-3 U (ratio 5.2).
#[test]
fn centre_line_converges_with_resolution() {
    let rs = runs();
    let at = |r: &Run| -> Vec<f64> { (0..16).map(|j| r.at((2 * j + 1) as f64 / 32.0)).collect() };
    let (p16, p32, p64) = (at(&rs[0]), at(&rs[1]), at(&rs[2]));
    let rms =
        |a: &[f64], b: &[f64]| (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    let (d1, d2) = (linf(&p16, &p32), linf(&p32, &p64));
    let (r1, r2) = (rms(&p16, &p32), rms(&p32, &p64));
    eprintln!(
        "max |u16 - u32| = {d1:.4e}, max |u32 - u64| = {d2:.4e} (ratio {:.2}); rms {r1:.4e}, {r2:.4e} (ratio {:.2})",
        d1 / d2,
        r1 / r2
    );
    assert!(
        d2 < d1,
        "max difference n=32 vs 64 ({d2:.4e} U) is not smaller than n=16 vs 32 ({d1:.4e} U)"
    );
    assert!(
        r2 < r1,
        "rms difference n=32 vs 64 ({r2:.4e} U) is not smaller than n=16 vs 32 ({r1:.4e} U)"
    );
}

/// (c) At n = 64 the centre-line u matches Ghia et al.'s Table I. The
/// profile is interpolated (cubic, walls included) to Ghia's 15 interior
/// points (the two wall points match by construction and are left out).
/// Measured max |Δu|: 0.0310 U (n = 16), 0.0112 U (n = 32), 0.0046 U
/// (n = 64, at y = 0.8516; RMS 0.0030 U). The remaining difference is of the
/// order of Ghia's own discretisation error (129² grid) plus the lattice
/// compressibility at lid Mach number 0.17.
/// Tolerance: max |Δu| ≤ 0.01 U at n = 64 (about twice the measured value).
#[test]
fn centre_line_matches_ghia_at_64() {
    let tol = 0.01;
    let g: Vec<(f64, f64)> = ghia().into_iter().filter(|&(y, _)| y > 0.0 && y < 1.0).collect();
    for r in runs() {
        let diffs: Vec<(f64, f64)> = g.iter().map(|&(y, u)| (y, r.at(y) - u)).collect();
        let (worst_y, worst) = diffs
            .iter()
            .copied()
            .fold((0.0, 0.0f64), |a, b| if b.1.abs() > a.1.abs() { b } else { a });
        let rms = (diffs.iter().map(|d| d.1 * d.1).sum::<f64>() / diffs.len() as f64).sqrt();
        eprintln!(
            "n = {}: vs Ghia max |du| = {:.4} U at y = {worst_y}, rms {rms:.4} U",
            r.n,
            worst.abs()
        );
        if r.n == 64 {
            eprintln!("n = 64 differences (y, u_lbm - u_ghia): {diffs:.4?}");
            assert!(
                worst.abs() <= tol,
                "n = 64: centre-line u differs from Ghia et al. by {:.4} U at y = {worst_y}, tolerance {tol} U",
                worst.abs()
            );
        }
    }
}
