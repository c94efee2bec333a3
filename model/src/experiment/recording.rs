//! Recorded time series: a time column and named channels.

use crate::error::Error;

/// Recorded time series: a time column and named channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample times, s (uniform, increasing).
    pub time: Vec<f64>,
    /// `(name, unit, samples)`.
    pub channels: Vec<(String, String, Vec<f64>)>,
}

impl Recording {
    /// Sampling rate, Hz.
    pub fn rate(&self) -> f64 {
        (self.time.len() - 1) as f64 / (self.time[self.time.len() - 1] - self.time[0])
    }

    /// Parses the CSV format: a header `time [s],NAME [unit],…` (units in
    /// brackets are optional), then one row per sample; `#` starts a comment
    /// line. Time must increase uniformly; every value must be finite.
    pub fn parse(text: &str, origin: &str) -> Result<Self, Error> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let at = |line: usize, path: String, reason: String| Error {
            origin: Some(origin.to_string()),
            path,
            line: Some(line),
            reason,
        };
        let Some((hl, header)) = lines.next() else {
            return Err(Error::field("", "the recording is empty").with_origin(origin));
        };
        let heads: Vec<(String, String)> = header
            .split(',')
            .map(|h| {
                let h = h.trim().trim_matches('"');
                match h.find('[') {
                    Some(p) => (
                        h[..p].trim().to_string(),
                        h[p + 1..].trim_end_matches(']').trim().to_string(),
                    ),
                    None => (h.to_string(), String::new()),
                }
            })
            .collect();
        if heads.len() < 2 || heads[0].0 != "time" {
            return Err(at(
                hl + 1,
                "header".into(),
                "the first column must be \"time [s]\", followed by the channels".into(),
            ));
        }
        for (i, (n, _)) in heads.iter().enumerate() {
            if n.is_empty() {
                return Err(at(hl + 1, format!("column {}", i + 1), "has no name".into()));
            }
            if heads[..i].iter().any(|(m, _)| m == n) {
                return Err(at(hl + 1, format!("channel {n}"), "appears twice".into()));
            }
        }
        let mut time = Vec::new();
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); heads.len() - 1];
        for (ln, line) in lines {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != heads.len() {
                return Err(at(
                    ln + 1,
                    "row".into(),
                    format!("has {} values, the header {} columns", cells.len(), heads.len()),
                ));
            }
            for (c, cell) in cells.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    at(
                        ln + 1,
                        format!("channel {}", heads[c].0),
                        format!("not a number: \"{}\"", cell.trim()),
                    )
                })?;
                if !v.is_finite() {
                    return Err(at(
                        ln + 1,
                        format!("channel {}", heads[c].0),
                        format!("must be finite, got {v}"),
                    ));
                }
                if c == 0 {
                    if let Some(&last) = time.last()
                        && v <= last
                    {
                        return Err(at(
                            ln + 1,
                            "channel time".into(),
                            format!("time must increase: {v} s follows {last} s"),
                        ));
                    }
                    time.push(v);
                } else {
                    data[c - 1].push(v);
                }
            }
        }
        if time.len() < 16 {
            return Err(
                Error::field("", format!("has {} samples; at least 16 are needed", time.len())).with_origin(origin),
            );
        }
        let dt = (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64;
        for (k, w) in time.windows(2).enumerate() {
            if ((w[1] - w[0]) - dt).abs() > 1e-6 * dt + 1e-12 {
                return Err(Error::field(
                    "channel time",
                    format!(
                        "sampling is not uniform: step {} s at sample {} differs from the mean {dt} s",
                        w[1] - w[0],
                        k + 1
                    ),
                )
                .with_origin(origin));
            }
        }
        Ok(Recording {
            time,
            channels: heads[1..]
                .iter()
                .cloned()
                .zip(data)
                .map(|((n, u), d)| (n, u, d))
                .collect(),
        })
    }

    /// The samples of channel `name`.
    pub fn channel(&self, name: &str, origin: &str) -> Result<&[f64], Error> {
        self.channels
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, _, d)| d.as_slice())
            .ok_or_else(|| {
                Error::field(
                    format!("channel {name}"),
                    format!(
                        "not in the recording; it has {}",
                        self.channels
                            .iter()
                            .map(|c| c.0.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
                .with_origin(origin)
            })
    }

    /// The CSV text [`Recording::parse`] reads.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("time [s]");
        for (n, u, _) in &self.channels {
            if u.is_empty() {
                s.push_str(&format!(",{n}"));
            } else {
                s.push_str(&format!(",{n} [{u}]"));
            }
        }
        s.push('\n');
        for (k, t) in self.time.iter().enumerate() {
            s.push_str(&format!("{t:?}"));
            for (_, _, d) in &self.channels {
                s.push_str(&format!(",{:e}", d[k]));
            }
            s.push('\n');
        }
        s
    }
}
