//! The sweep's plot: cost against each error, one panel per error. Colour tells particle counts
//! apart and the marker the solver; on each panel a line per particle count joins the runs no
//! cheaper run beats on that panel's error (the frontier a reader can follow at a glance), and
//! a ring marks the runs on the Pareto front of all three measures.

use super::TradeRow;
use crate::sim::physics::SolverKind;
use plotters::prelude::*;
use std::path::Path;

/// The colour of the `k`-th particle count.
fn count_colour(k: usize) -> RGBColor {
    const COLOURS: [RGBColor; 5] = [
        RGBColor(31, 119, 180),
        RGBColor(230, 120, 20),
        RGBColor(44, 160, 44),
        RGBColor(200, 40, 40),
        RGBColor(120, 80, 170),
    ];
    COLOURS[k % COLOURS.len()]
}

/// The runs of one particle count that no cheaper clean run beats on `metric`, cheapest first.
pub fn frontier(rows: &[TradeRow], particles: usize, metric: impl Fn(&TradeRow) -> f64) -> Vec<(f64, f64)> {
    let mut runs: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.config.particles == particles && r.escaped == 0)
        .map(|r| (r.wall_seconds, metric(r)))
        .filter(|(c, m)| c.is_finite() && m.is_finite())
        .collect();
    runs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut best = f64::INFINITY;
    runs.into_iter()
        .filter(|&(_, m)| {
            let better = m < best;
            best = best.min(m);
            better
        })
        .collect()
}

/// The frontier as a staircase: each run's error holds until a costlier run lowers it, and the
/// last holds on to `right` (the best any larger budget buys).
fn staircase(front: &[(f64, f64)], right: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * front.len() + 1);
    for (k, &(c, m)) in front.iter().enumerate() {
        if k > 0 {
            out.push((c, front[k - 1].1));
        }
        out.push((c, m));
    }
    if let Some(&(c, m)) = front.last()
        && right > c
    {
        out.push((right, m));
    }
    out
}

/// Plots the rows into a PNG at `path`.
pub fn plot_png(rows: &[TradeRow], path: &Path) -> Result<(), String> {
    let (w, h) = (1200u32, 560u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
        .map_err(|_| "cannot load the plot font".to_string())?;
    let mut counts: Vec<usize> = rows.iter().map(|r| r.config.particles).collect();
    counts.sort_unstable();
    counts.dedup();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((1, 2));
        let cost = |r: &TradeRow| r.wall_seconds.max(1e-3);
        let (lo, hi) = rows.iter().map(cost).fold((f64::MAX, f64::MIN), |(a, b), c| (a.min(c), b.max(c)));
        let (lo, hi) = if lo <= hi { (lo * 0.8, hi * 1.25) } else { (0.01, 10.0) };
        type Metric = fn(&TradeRow) -> f64;
        let metrics: [(&str, Metric); 2] = [
            ("largest surge-front error vs Martin & Moyce (%)", |r| 100.0 * r.front_error()),
            ("mean density error (%)", |r| 100.0 * r.mean_density_error),
        ];
        for (panel, (name, metric)) in panels.iter().zip(metrics) {
            let top = rows.iter().map(metric).filter(|v| v.is_finite()).fold(1.0f64, f64::max) * 1.1;
            let mut chart = ChartBuilder::on(panel)
                .caption(name, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d((lo..hi).log_scale(), 0.0..top)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("wall seconds to T = 3 (log)")
                .y_desc(name.split(" (").next().unwrap_or(name))
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, &n) in counts.iter().enumerate() {
                let colour = count_colour(k);
                let line = staircase(&frontier(rows, n, |r| metric(r).min(top)), hi);
                chart
                    .draw_series(LineSeries::new(line.iter().map(|&(c, m)| (c.max(1e-3), m)), colour.stroke_width(2)))
                    .map_err(|e| e.to_string())?
                    .label(format!("{n} particles: frontier"))
                    .legend(move |(x, y)| PathElement::new([(x - 8, y), (x + 8, y)], colour.stroke_width(2)));
                for solver in [SolverKind::Wcsph, SolverKind::Pbf] {
                    let pts: Vec<(f64, f64)> = rows
                        .iter()
                        .filter(|r| r.config.particles == n && r.config.physics.solver == solver)
                        .map(|r| (cost(r), metric(r).min(top)))
                        .collect();
                    let style = colour.filled();
                    match solver {
                        SolverKind::Wcsph => chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, style))),
                        SolverKind::Pbf => chart.draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 6, style))),
                    }
                    .map_err(|e| e.to_string())?;
                }
            }
            let front: Vec<(f64, f64)> =
                rows.iter().filter(|r| r.pareto).map(|r| (cost(r), metric(r).min(top))).collect();
            chart
                .draw_series(front.iter().map(|&p| Circle::new(p, 9, BLACK.stroke_width(1))))
                .map_err(|e| e.to_string())?
                .label("on the Pareto front of all three")
                .legend(|(x, y)| Circle::new((x, y), 6, BLACK.stroke_width(1)));
            // The marker legend: what the shapes stand for, drawn in grey.
            let grey = RGBColor(110, 110, 110).filled();
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(|e| e.to_string())?
                .label("WCSPH (circle)")
                .legend(move |(x, y)| Circle::new((x, y), 5, grey));
            chart
                .draw_series(std::iter::empty::<TriangleMarker<(f64, f64), i32>>())
                .map_err(|e| e.to_string())?
                .label("PBF (triangle)")
                .legend(move |(x, y)| TriangleMarker::new((x, y), 6, grey));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    image::save_buffer(path, &buf, w, h, image::ColorType::Rgb8).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trade::default_configs;

    fn row(particles: usize, cost: f64, error: f64, escaped: usize) -> TradeRow {
        let mut config = default_configs(&[particles]).unwrap()[0];
        config.particles = particles;
        TradeRow {
            config,
            wall_seconds: cost,
            front_errors: [error, 0.0, 0.0, 0.0],
            rightmost_errors: [error, 0.0, 0.0, 0.0],
            mean_density_error: 0.0,
            max_density_error: 0.0,
            escaped,
            substeps: 1,
            pareto: false,
        }
    }

    #[test]
    fn the_frontier_keeps_each_run_that_beats_every_cheaper_one() {
        let rows = [
            row(2000, 3.0, 0.02, 0),
            row(2000, 1.0, 0.10, 0),
            row(2000, 2.0, 0.12, 0), // costs more than the first, no better: off
            row(2000, 4.0, 0.01, 0),
            row(2000, 0.5, 0.00, 7), // leaked: never on it
            row(8000, 0.1, 0.00, 0), // another count
        ];
        let f = frontier(&rows, 2000, TradeRow::front_error);
        assert_eq!(f, [(1.0, 0.10), (3.0, 0.02), (4.0, 0.01)]);
        assert_eq!(staircase(&f, 5.0), [(1.0, 0.10), (3.0, 0.10), (3.0, 0.02), (4.0, 0.02), (4.0, 0.01), (5.0, 0.01)]);
    }

    #[test]
    fn the_plot_is_written() {
        let rows = [row(2000, 1.0, 0.1, 0), row(8000, 2.0, 0.05, 0)];
        let path = std::env::temp_dir().join(format!("mazeflow-plot-{}.png", std::process::id()));
        plot_png(&rows, &path).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (1200, 560));
        // Both counts' colours are on the picture.
        for c in [count_colour(0), count_colour(1)] {
            assert!(img.pixels().any(|p| p.0 == [c.0, c.1, c.2]), "{c:?}");
        }
        std::fs::remove_file(&path).ok();
    }
}
