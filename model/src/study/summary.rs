//! What a study's rows say together: each metric's statistics, how
//! strongly each varied value drives each metric (rank correlation), and
//! the documents the command writes and the Python package returns (the
//! table's columns, `summary.json`, the best design's TOML).

use super::{Method, Optimisation, Row, Study};
use crate::error::Error;
use serde_json::{Map, Value, json};

impl Study {
    /// The numeric columns of the variants' table: `index`, the varied
    /// values ([`Study::value_columns`]), the metrics by name, `feasible`.
    pub fn table_columns(&self) -> Vec<String> {
        let mut c = vec!["index".to_string()];
        c.extend(self.value_columns());
        c.extend(self.metrics.iter().map(|m| m.name.clone()));
        c.push("feasible".into());
        c
    }

    /// The best row: the feasible one with the least value of
    /// `[run] minimise` (the first of equals), if the study names one.
    pub fn best<'r>(&self, rows: &'r [Row]) -> Option<&'r Row> {
        let m = self.run.minimise?;
        rows.iter()
            .filter(|r| r.feasible)
            .min_by(|a, b| a.metrics[m].total_cmp(&b.metrics[m]))
    }

    /// `summary.json`: per metric its statistics over the rows, the rank
    /// correlation of every varied value with every metric, the study as
    /// read, the method and seed, the counts, the best row; for `optimise`
    /// (`search`) the evaluations used, whether the search converged and
    /// its history.
    pub fn summary(&self, rows: &[Row], interrupted: bool, seconds: f64, search: Option<&Optimisation>) -> Value {
        let columns = self.value_columns();
        let mut metrics = Map::new();
        let mut sensitivity = Map::new();
        for (k, m) in self.metrics.iter().enumerate() {
            let st = statistics(rows.iter().map(|r| r.metrics[k]));
            metrics.insert(
                m.name.clone(),
                json!({
                    "kind": m.kind.name(), "band": m.band, "count": st.count,
                    "mean": st.mean, "sd": st.sd, "min": st.min, "p5": st.p5, "p50": st.p50,
                    "p95": st.p95, "max": st.max,
                }),
            );
            let y: Vec<f64> = rows.iter().map(|r| r.metrics[k]).collect();
            let mut by_value = Map::new();
            for (c, name) in columns.iter().enumerate() {
                let x: Vec<f64> = rows.iter().map(|r| r.values[c]).collect();
                by_value.insert(name.clone(), json!(rank_correlation(&x, &y)));
            }
            sensitivity.insert(m.name.clone(), Value::Object(by_value));
        }
        let (method, seed) = match self.run.method {
            Method::MonteCarlo { seed, .. } => ("monte-carlo", Some(seed)),
            Method::Grid => ("grid", None),
            Method::Optimise { seed, .. } => ("optimise", Some(seed)),
        };
        let mut doc = json!({
            "study": self.text,
            "origin": self.origin,
            "isolator": self.isolator_origin,
            "method": method,
            "seed": seed,
            "variants": self.len(),
            "evaluated": rows.len(),
            "feasible": rows.iter().filter(|r| r.feasible).count(),
            "interrupted": interrupted,
            "seconds": seconds,
            "metrics": metrics,
            "sensitivity": sensitivity,
            "best": self.best(rows).map(|b| self.row_object(b)),
        });
        if let Some(o) = search {
            doc["evaluations"] = json!(o.rows.len());
            doc["converged"] = json!(o.converged);
            doc["history"] = json!(o.history.iter().map(|(n, f)| json!([n, f])).collect::<Vec<_>>());
        }
        doc
    }

    /// A row as an object with the keys of the variants' table (and `reason`).
    pub fn row_object(&self, r: &Row) -> Value {
        let mut o = Map::new();
        o.insert("index".into(), json!(r.index));
        for (c, v) in self.value_columns().iter().zip(&r.values) {
            o.insert(c.clone(), json!(v));
        }
        for (m, v) in self.metrics.iter().zip(&r.metrics) {
            o.insert(m.name.clone(), json!(v));
        }
        o.insert("feasible".into(), json!(r.feasible));
        o.insert("reason".into(), json!(r.reason));
        Value::Object(o)
    }

    /// A row's design as an isolator TOML every command reads: the base's
    /// text with the row's values; a tabulated or modal foundation's files
    /// by the paths they were found at, so that it reads from anywhere.
    pub fn design_toml(&self, r: &Row) -> Result<String, Error> {
        let mut changes = self.changes(&r.values);
        let absolute = |file: &std::path::Path| -> toml_edit::Value {
            let path = std::path::absolute(file).unwrap_or_else(|_| file.to_path_buf());
            path.display().to_string().into()
        };
        match &self.base.foundation.kind {
            crate::config::FoundationKind::Tabulated { file, .. } => {
                changes.push(("foundation.file".into(), Some(absolute(file))));
            }
            crate::config::FoundationKind::Modal(m) => {
                changes.push(("foundation.file".into(), Some(absolute(&m.file))));
                if let Some(g) = &m.static_compliance_file {
                    changes.push(("foundation.static_compliance".into(), Some(absolute(g))));
                }
            }
            _ => {}
        }
        let text = crate::edit::edit(&self.isolator_text, &changes)?;
        Ok(format!(
            "# Variant {} of the study {}, written by isolator study.\n{text}",
            r.index, self.origin
        ))
    }
}

impl Row {
    /// The row's numbers in [`Study::table_columns`] order (`feasible` 1 or 0).
    pub fn numbers(&self) -> Vec<f64> {
        let mut v = vec![self.index as f64];
        v.extend(&self.values);
        v.extend(&self.metrics);
        v.push(f64::from(u8::from(self.feasible)));
        v
    }
}

/// A metric's statistics over the variants where it is finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Statistics {
    /// How many values (the finite ones).
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1); 0 for one value.
    pub sd: f64,
    /// Smallest.
    pub min: f64,
    /// 5th percentile (linear between order statistics, as numpy's default).
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// The statistics of the finite values of `xs`; NaN fields when there is none.
pub fn statistics(xs: impl IntoIterator<Item = f64>) -> Statistics {
    let mut v: Vec<f64> = xs.into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return Statistics {
            count: 0,
            mean: f64::NAN,
            sd: f64::NAN,
            min: f64::NAN,
            p5: f64::NAN,
            p50: f64::NAN,
            p95: f64::NAN,
            max: f64::NAN,
        };
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let q = |p: f64| {
        let h = p * (n - 1) as f64;
        let lo = h.floor() as usize;
        let hi = (lo + 1).min(n - 1);
        v[lo] + (h - lo as f64) * (v[hi] - v[lo])
    };
    Statistics {
        count: n,
        mean,
        sd,
        min: v[0],
        p5: q(0.05),
        p50: q(0.5),
        p95: q(0.95),
        max: v[n - 1],
    }
}

/// Spearman's rank correlation of the pairs `(x, y)` where both are finite
/// (ties by their mean rank); NaN for fewer than three pairs or a constant
/// side.
pub fn rank_correlation(x: &[f64], y: &[f64]) -> f64 {
    let pairs: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    if pairs.len() < 3 {
        return f64::NAN;
    }
    let rx = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let ry = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    pearson(&rx, &ry)
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let mean_rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = mean_rank;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa == 0.0 || sbb == 0.0 {
        return f64::NAN;
    }
    sab / (saa * sbb).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// numpy's percentiles of 1..=20 (linear method) and the sample sd.
    #[test]
    fn statistics_of_one_to_twenty() {
        let s = statistics((1..=20).map(f64::from).chain([f64::NAN]));
        assert_eq!(s.count, 20);
        assert_eq!((s.min, s.max, s.mean), (1.0, 20.0, 10.5));
        // numpy.percentile(range(1, 21), [5, 50, 95]) = 1.95, 10.5, 19.05
        assert!((s.p5 - 1.95).abs() < 1e-12 && (s.p50 - 10.5).abs() < 1e-12 && (s.p95 - 19.05).abs() < 1e-12);
        // numpy.std(range(1, 21), ddof=1) = 5.916079783099616
        assert!((s.sd - 5.916079783099616).abs() < 1e-12);
    }

    /// A monotone relation has rank correlation ±1 whatever its shape;
    /// scipy.stats.spearmanr([1, 2, 2, 3, 5], [2, 1, 4, 3, 6]) = 0.6668859288553503.
    #[test]
    fn rank_correlation_of_known_pairs() {
        let x: Vec<f64> = (1..=30).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| v.powi(3)).collect();
        let z: Vec<f64> = x.iter().map(|v| -v.ln()).collect();
        assert!((rank_correlation(&x, &y) - 1.0).abs() < 1e-12);
        assert!((rank_correlation(&x, &z) + 1.0).abs() < 1e-12);
        let r = rank_correlation(&[1.0, 2.0, 2.0, 3.0, 5.0], &[2.0, 1.0, 4.0, 3.0, 6.0]);
        assert!((r - 0.6668859288553503).abs() < 1e-12, "{r}");
        assert!(rank_correlation(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_nan());
    }
}
