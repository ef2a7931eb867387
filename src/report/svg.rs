//! A small hand-written SVG writer for the report's plots: log–log axes with decade ticks, one polyline with
//! point markers per series, the Pareto front as a dashed line through ringed points, and a legend.
//!
//! Elements carry classes so the structure is checkable: `series` (one `<polyline>` per series), `point`,
//! `pareto` (the front's `<polyline>`), `pareto-point`.

use super::{Case, Row};
use std::fmt::Write;

/// One named series of (x, y) points; `pareto[i]` marks point i as on the front (same length as `points`, or
/// empty for none).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub pareto: Vec<bool>,
}

const WIDTH: f64 = 760.0;
const HEIGHT: f64 = 480.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 210.0;
const TOP: f64 = 44.0;
const BOTTOM: f64 = 64.0;
const COLOURS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"];

/// Text safe inside an element or a quoted attribute.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Decade range `[lo, hi]` (exponents) covering the positive finite values, at least one decade wide.
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v.log10());
        hi = hi.max(v.log10());
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let (a, mut b) = (lo.floor() as i32, hi.ceil() as i32);
    if b <= a {
        b = a + 1;
    }
    (a, b)
}

fn label(e: i32) -> String {
    match e {
        0 => "1".into(),
        1 => "10".into(),
        e => format!("1e{e}"),
    }
}

/// A log–log plot of the series. Points with a non-positive or non-finite coordinate cannot be drawn on log axes;
/// they are left out and counted in a note under the plot.
pub fn plot(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let drawable = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite() && p.0 > 0.0 && p.1 > 0.0;
    let all = || series.iter().flat_map(|s| s.points.iter().copied()).filter(drawable);
    let (x0, x1) = decades(all().map(|p| p.0));
    let (y0, y1) = decades(all().map(|p| p.1));
    let (pw, ph) = (WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM);
    let sx = |x: f64| LEFT + (x.log10() - x0 as f64) / (x1 - x0) as f64 * pw;
    let sy = |y: f64| TOP + ph - (y.log10() - y0 as f64) / (y1 - y0) as f64 * ph;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} \
         {HEIGHT}\" font-family=\"sans-serif\" font-size=\"12\">"
    );
    let _ = writeln!(s, "<rect width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"white\"/>");
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">{}</text>",
        LEFT + pw / 2.0,
        escape(title)
    );
    // grid: light lines at 2..9 × 10^e, darker at the decades
    let minor = |lo: i32, hi: i32| -> Vec<f64> {
        (lo..hi)
            .flat_map(|e| (2..10).map(move |m| m as f64 * 10f64.powi(e)))
            .collect()
    };
    let _ = writeln!(s, "<g class=\"minor\" stroke=\"#eee\" stroke-width=\"1\">");
    for v in minor(x0, x1) {
        let x = sx(v);
        let _ = writeln!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\"/>",
            TOP + ph
        );
    }
    for v in minor(y0, y1) {
        let y = sy(v);
        let _ = writeln!(
            s,
            "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\"/>",
            LEFT + pw
        );
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(s, "<g class=\"axes\" stroke=\"#bbb\" stroke-width=\"1\">");
    for e in x0..=x1 {
        let x = sx(10f64.powi(e));
        let _ = writeln!(
            s,
            "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\"/>",
            TOP + ph
        );
    }
    for e in y0..=y1 {
        let y = sy(10f64.powi(e));
        let _ = writeln!(
            s,
            "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\"/>",
            LEFT + pw
        );
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        "<rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"black\"/>"
    );
    let _ = writeln!(s, "<g class=\"labels\">");
    for e in x0..=x1 {
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            sx(10f64.powi(e)),
            TOP + ph + 18.0,
            label(e)
        );
    }
    for e in y0..=y1 {
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            LEFT - 6.0,
            sy(10f64.powi(e)) + 4.0,
            label(e)
        );
    }
    // a single decade gets labels at 2 and 5 too
    for (lo, hi, horizontal) in [(x0, x1, true), (y0, y1, false)] {
        if hi - lo != 1 {
            continue;
        }
        for m in [2.0, 5.0] {
            let v = m * 10f64.powi(lo);
            let text = format!("{v}");
            let _ = if horizontal {
                writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#666\">{text}</text>",
                    sx(v),
                    TOP + ph + 18.0
                )
            } else {
                writeln!(
                    s,
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#666\">{text}</text>",
                    LEFT - 6.0,
                    sy(v) + 4.0
                )
            };
        }
    }
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
        LEFT + pw / 2.0,
        HEIGHT - 24.0,
        escape(x_label)
    );
    let _ = writeln!(
        s,
        "<text x=\"18\" y=\"{:.1}\" text-anchor=\"middle\" transform=\"rotate(-90 18 {:.1})\">{}</text>",
        TOP + ph / 2.0,
        TOP + ph / 2.0,
        escape(y_label)
    );
    let _ = writeln!(s, "</g>");
    // series
    let mut front = Vec::new();
    let mut hidden = 0usize;
    for (k, ser) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let mut pts: Vec<(f64, f64, bool)> = ser
            .points
            .iter()
            .enumerate()
            .map(|(i, &p)| (p.0, p.1, ser.pareto.get(i).copied().unwrap_or(false)))
            .collect();
        hidden += pts.iter().filter(|p| !drawable(&(p.0, p.1))).count();
        pts.retain(|p| drawable(&(p.0, p.1)));
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let line: Vec<String> = pts.iter().map(|p| format!("{:.1},{:.1}", sx(p.0), sy(p.1))).collect();
        let _ = writeln!(s, "<g class=\"variant\" data-name=\"{}\">", escape(&ser.name));
        let _ = writeln!(
            s,
            "<polyline class=\"series\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\" points=\"{}\"/>",
            line.join(" ")
        );
        for p in &pts {
            let _ = writeln!(
                s,
                "<circle class=\"point\" cx=\"{:.1}\" cy=\"{:.1}\" r=\"3.5\" fill=\"{colour}\"/>",
                sx(p.0),
                sy(p.1)
            );
            if p.2 {
                front.push((p.0, p.1));
            }
        }
        let _ = writeln!(s, "</g>");
    }
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let line: Vec<String> = front.iter().map(|p| format!("{:.1},{:.1}", sx(p.0), sy(p.1))).collect();
    let _ = writeln!(s, "<g class=\"front\">");
    let _ = writeln!(
        s,
        "<polyline class=\"pareto\" fill=\"none\" stroke=\"black\" stroke-width=\"1\" stroke-dasharray=\"5 3\" \
         points=\"{}\"/>",
        line.join(" ")
    );
    for p in &front {
        let _ = writeln!(
            s,
            "<circle class=\"pareto-point\" cx=\"{:.1}\" cy=\"{:.1}\" r=\"7\" fill=\"none\" stroke=\"black\"/>",
            sx(p.0),
            sy(p.1)
        );
    }
    let _ = writeln!(s, "</g>");
    // legend
    let lx = LEFT + pw + 16.0;
    let _ = writeln!(s, "<g class=\"legend\">");
    for (k, ser) in series.iter().enumerate() {
        let y = TOP + 10.0 + 20.0 * k as f64;
        let colour = COLOURS[k % COLOURS.len()];
        let _ = writeln!(
            s,
            "<line x1=\"{lx:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{colour}\" stroke-width=\"1.5\"/>",
            lx + 22.0
        );
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"3.5\" fill=\"{colour}\"/>",
            lx + 11.0
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
            lx + 28.0,
            y + 4.0,
            escape(&ser.name)
        );
    }
    let y = TOP + 10.0 + 20.0 * series.len() as f64;
    let _ = writeln!(
        s,
        "<line x1=\"{lx:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"black\" stroke-dasharray=\"5 3\"/>",
        lx + 22.0
    );
    let _ = writeln!(
        s,
        "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"7\" fill=\"none\" stroke=\"black\"/>",
        lx + 11.0
    );
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\">Pareto front</text>",
        lx + 28.0,
        y + 4.0
    );
    let _ = writeln!(s, "</g>");
    if hidden > 0 {
        let _ = writeln!(
            s,
            "<text class=\"note\" x=\"{LEFT}\" y=\"{:.1}\">{hidden} point(s) with zero or undefined error not \
             drawn</text>",
            HEIGHT - 6.0
        );
    }
    let _ = writeln!(s, "</svg>");
    s
}

/// The plot of one case: error against wall time, one series per variant (in order of first appearance).
pub fn case_plot(case: Case, rows: &[&Row]) -> String {
    let mut series: Vec<Series> = Vec::new();
    for r in rows {
        let k = match series.iter().position(|s| s.name == r.variant) {
            Some(k) => k,
            None => {
                series.push(Series {
                    name: r.variant.to_string(),
                    ..Series::default()
                });
                series.len() - 1
            }
        };
        series[k].points.push((r.seconds, r.error));
        series[k].pareto.push(r.pareto);
    }
    plot(
        &format!("{}: error against wall time", case.title()),
        "wall time (s)",
        case.error_label(),
        &series,
    )
}
