//! Cautions printed before a run's first step: set-ups that run, but not as
//! their author probably meant. Each line starts with `caution` and names the
//! setting to change; none of them stops the run.

use detailflow::control::ControlSet;

/// Evaluations of a set's track spread over the run (see [`ControlSet::survey`]).
const SURVEY_SAMPLES: usize = 257;

/// A frame interval longer than the run leaves the dump with frame 0 alone.
pub fn frames(frame_interval_s: f64, duration_s: f64) -> Option<String> {
    (frame_interval_s.is_finite() && frame_interval_s > duration_s && duration_s > 0.0).then(|| {
        format!(
            "caution        a frame every {frame_interval_s:.4} s is longer than the run's {duration_s:.4} s: the dump \
             will hold frame 0 only; give a frame rate of at least {:.1} per second (--fps or `output.fps`)",
            (10.0 / duration_s).ceil() / 10.0
        )
    })
}

/// Where the solver's units meet the scene's: `len` metres and `time`
/// seconds per solver unit, the domain box in solver units, the run's
/// simulated times in solver units, and the fastest flow the time step is
/// chosen for (m/s; `None` for adaptive steps) with what to change for a
/// faster one (`advice(speed in m/s)`).
pub struct SetFrame<'a> {
    pub len: f64,
    pub time: f64,
    pub lo: [f32; 3],
    pub hi: [f32; 3],
    pub t0: f64,
    pub t1: f64,
    pub max_speed: Option<(f64, &'a dyn Fn(f64) -> String)>,
}

/// Cautions for control sets that never act on the run (inactive over it, or
/// never within their radius of the domain) and for tracks that move faster
/// than the speed the time step is chosen for (the velocity force drives the
/// fluid towards them, so such a run stops at the speed check).
pub fn sets(sets: &mut [ControlSet], f: &SetFrame<'_>) -> Vec<String> {
    let mut out = Vec::new();
    for set in sets {
        let s = set.survey(f.t0, f.t1, f.lo, f.hi, SURVEY_SAMPLES);
        let name = &set.name;
        if !s.active {
            out.push(format!(
                "caution        control set `{name}` is not active during the run (its window `start`/`end` lies \
                 outside it): it exerts no force"
            ));
            continue;
        }
        if !s.reaches {
            out.push(format!(
                "caution        control set `{name}` never comes within its radius of the domain during the run: it \
                 exerts no force; move its particles inside the domain"
            ));
        }
        if s.wider {
            let diag = (0..3).map(|c| ((f.hi[c] - f.lo[c]) as f64).powi(2)).sum::<f64>().sqrt() * f.len;
            out.push(format!(
                "caution        control set `{name}` has a kernel radius of {:.3} m, wider than the whole domain \
                 ({diag:.3} m across): its weights barely vary over the fluid, so it steers everything at once; \
                 give a smaller `radius` or `spacing`",
                set.kernel().radius() as f64 * f.len
            ));
        }
        let speed = s.speed as f64 * f.len / f.time;
        if let Some((max, advice)) = f.max_speed {
            if speed > max {
                let (i, t) = s.fastest;
                out.push(format!(
                    "caution        control set `{name}` moves its particles at up to {speed:.3} m/s (particle {i} at \
                     t = {:.3} s), above the {max:.3} m/s the time step is chosen for: where the velocity force \
                     follows them the flow will outrun it; {}, or slow the track (`scale`)",
                    t * f.time,
                    advice(speed)
                ));
            }
        }
    }
    out
}
