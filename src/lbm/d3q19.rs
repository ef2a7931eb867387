//! The D3Q19 velocity set (paper §2, eq. 2: weights 1/3, 1/18, 1/36).
//!
//! Direction numbering used everywhere in the crate:
//!
//! | i  | c_i        | w_i  |   | i  | c_i         | w_i  |
//! |----|------------|------|---|----|-------------|------|
//! | 0  | ( 0, 0, 0) | 1/3  |   | 10 | (-1, 1, 0)  | 1/36 |
//! | 1  | ( 1, 0, 0) | 1/18 |   | 11 | ( 1, 0, 1)  | 1/36 |
//! | 2  | (-1, 0, 0) | 1/18 |   | 12 | (-1, 0,-1)  | 1/36 |
//! | 3  | ( 0, 1, 0) | 1/18 |   | 13 | ( 1, 0,-1)  | 1/36 |
//! | 4  | ( 0,-1, 0) | 1/18 |   | 14 | (-1, 0, 1)  | 1/36 |
//! | 5  | ( 0, 0, 1) | 1/18 |   | 15 | ( 0, 1, 1)  | 1/36 |
//! | 6  | ( 0, 0,-1) | 1/18 |   | 16 | ( 0,-1,-1)  | 1/36 |
//! | 7  | ( 1, 1, 0) | 1/36 |   | 17 | ( 0, 1,-1)  | 1/36 |
//! | 8  | (-1,-1, 0) | 1/36 |   | 18 | ( 0,-1, 1)  | 1/36 |
//! | 9  | ( 1,-1, 0) | 1/36 |   |    |             |      |
//!
//! Directions come in opposite pairs `(2p-1, 2p)` for `p = 1..=9`, so
//! `opp(i) = i + 1` for odd `i` and `i - 1` for even `i > 0`. The kernels work
//! on these nine pairs: the pair sum carries the even (symmetric) moments, the
//! pair difference the odd ones, which is what TRT relaxes separately.

/// Number of discrete velocities.
pub const Q: usize = 19;
/// Number of opposite pairs (all directions but the rest one).
pub const PAIRS: usize = 9;

/// Lattice velocities `c_i`.
pub const C: [[i32; 3]; Q] = [
    [0, 0, 0],
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
    [1, 1, 0],
    [-1, -1, 0],
    [1, -1, 0],
    [-1, 1, 0],
    [1, 0, 1],
    [-1, 0, -1],
    [1, 0, -1],
    [-1, 0, 1],
    [0, 1, 1],
    [0, -1, -1],
    [0, 1, -1],
    [0, -1, 1],
];

const W0: f32 = 1.0 / 3.0;
const WS: f32 = 1.0 / 18.0;
const WD: f32 = 1.0 / 36.0;

/// Lattice weights `w_i`.
pub const W: [f32; Q] = [
    W0, WS, WS, WS, WS, WS, WS, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD,
];

/// Index of the opposite direction: `C[OPP[i]] == -C[i]`.
pub const OPP: [usize; Q] = [0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13, 16, 15, 18, 17];

/// Squared lattice speed of sound, `c_s² = 1/3`.
pub const CS2: f32 = 1.0 / 3.0;

/// `c_i · u` for the first member of each pair, written out so the kernels
/// never multiply by a zero component.
#[inline(always)]
pub fn pair_dot<T>(p: usize, x: T, y: T, z: T, add: impl Fn(T, T) -> T, sub: impl Fn(T, T) -> T) -> T
where
    T: Copy,
{
    match p {
        0 => x,
        1 => y,
        2 => z,
        3 => add(x, y),
        4 => sub(x, y),
        5 => add(x, z),
        6 => sub(x, z),
        7 => add(y, z),
        _ => sub(y, z),
    }
}

/// Density and momentum `(ρ, j = Σ c_i f_i)` of one cell from its shifted
/// populations `g_i = f_i − w_i`, through the opposite pairs.
#[inline(always)]
pub fn density_momentum(g: &[f32; Q]) -> (f32, [f32; 3]) {
    let rho = 1.0 + g.iter().sum::<f32>();
    let d: [f32; PAIRS] = core::array::from_fn(|p| g[2 * p + 1] - g[2 * p + 2]);
    let jx = d[0] + d[3] + d[4] + d[5] + d[6];
    let jy = d[1] + d[3] - d[4] + d[7] + d[8];
    let jz = d[2] + d[5] - d[6] + d[7] - d[8];
    (rho, [jx, jy, jz])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocity_set_is_consistent() {
        let wsum: f32 = W.iter().sum();
        assert!((wsum - 1.0).abs() < 1e-6);
        for i in 0..Q {
            for a in 0..3 {
                assert_eq!(C[OPP[i]][a], -C[i][a], "opp of {i}");
            }
            assert_eq!(OPP[OPP[i]], i);
        }
        // second moment: sum w c_a c_b = cs² δ_ab
        for a in 0..3 {
            for b in 0..3 {
                let m: f32 = (0..Q).map(|i| W[i] * (C[i][a] * C[i][b]) as f32).sum();
                let want = if a == b { CS2 } else { 0.0 };
                assert!((m - want).abs() < 1e-6);
            }
        }
        // density_momentum agrees with the table
        let g: [f32; Q] = core::array::from_fn(|i| 0.01 * (i as f32 * 0.37).sin());
        let (rho, j) = density_momentum(&g);
        assert!((rho - 1.0 - g.iter().sum::<f32>()).abs() < 1e-6);
        for a in 0..3 {
            let want: f32 = (0..Q).map(|i| C[i][a] as f32 * g[i]).sum();
            assert!((j[a] - want).abs() < 1e-6);
        }
        // pair_dot agrees with the table
        for p in 0..PAIRS {
            let i = 2 * p + 1;
            let d = pair_dot(p, 1.0f32, 10.0, 100.0, |a, b| a + b, |a, b| a - b);
            let want = C[i][0] as f32 + 10.0 * C[i][1] as f32 + 100.0 * C[i][2] as f32;
            assert_eq!(d, want, "pair {p}");
        }
    }
}
