//! `method = "optimise"`: the constrained minimum of one metric over the
//! varied values' bounds, by differential evolution (DE/current-to-best/1
//! with binomial crossover; Deb's rules for the constraints) and then a
//! compass search from the best point that stops at a local optimum.
//!
//! The search runs in the unit cube of the bounds. Every random choice of
//! a generation comes from that generation's own stream (the seed and the
//! generation's number), drawn before its trial points are evaluated, so
//! the evaluations of a generation may run in any order and on any number
//! of threads or workers and the search is the same, bit for bit.

use super::{Method, Row, Spread, Stream, Study};

/// The search's result: every evaluation as a row (in order), the best
/// feasible objective after each generation or polish step, whether the
/// compass search reached its finest step (a local optimum to 10⁻⁴ of the
/// bounds in every coordinate), the evaluations used.
#[derive(Debug, Clone)]
pub struct Optimisation {
    /// Every evaluated variant, `index` its evaluation's number.
    pub rows: Vec<Row>,
    /// (evaluations used, best feasible objective so far), per generation
    /// and polish step.
    pub history: Vec<(usize, f64)>,
    /// Whether the compass search ended at its finest step.
    pub converged: bool,
}

/// What evaluates a batch of the search's points: `(first, points)` to
/// their rows in order, `None` to stop ([`Study::optimise`]).
pub type Evaluate<'a> = dyn FnMut(usize, &[Vec<f64>]) -> Option<Vec<Row>> + 'a;

/// Finest step of the compass search, as a fraction of each bound's range.
const FINEST: f64 = 1e-4;

impl Study {
    /// The optimiser's budget (evaluations) and seed, if the study optimises.
    pub fn optimisation(&self) -> Option<(usize, u64)> {
        match self.run.method {
            Method::Optimise { budget, seed } => Some((budget, seed)),
            _ => None,
        }
    }

    /// Runs the search; `evaluate(first, points)` evaluates the variants
    /// `points` (values in column order) as evaluations `first`,
    /// `first + 1`, … and returns their rows in order (on any threads: the
    /// rows must be [`super::Evaluator::row_of`]'s), or `None` to stop the
    /// search there (Ctrl-C). For a study whose method is not `optimise`,
    /// no evaluation and an empty result.
    pub fn optimise(&self, evaluate: &mut Evaluate<'_>) -> Optimisation {
        let mut out = Optimisation {
            rows: Vec::new(),
            history: Vec::new(),
            converged: false,
        };
        let (Some((budget, seed)), Some(objective)) = (self.optimisation(), self.run.minimise) else {
            return out;
        };
        let (low, high) = self.bounds();
        let d = low.len();
        let to_values = |u: &[f64]| -> Vec<f64> {
            (0..d)
                .map(|j| {
                    if u[j] >= 1.0 {
                        high[j]
                    } else {
                        low[j] + u[j] * (high[j] - low[j])
                    }
                })
                .collect()
        };
        let mut run = |points: &[Vec<f64>], out: &mut Optimisation| -> Option<Vec<Row>> {
            let values: Vec<Vec<f64>> = points.iter().map(|u| to_values(u)).collect();
            let rows = evaluate(out.rows.len(), &values)?;
            out.rows.extend(rows.iter().cloned());
            Some(rows)
        };
        let score = |r: &Row| Score::of(self, r, objective);
        // the polish's share of the budget: enough for a few halvings
        let reserve = (budget / 5).min(40 * d).max(2 * d).min(budget);
        let np = (10 * d).clamp(8, 80).min(budget - reserve).max(4);

        // the first generation: the base design (in the bounds) and random points
        let mut rng = Stream::new(seed, 0);
        let base: Vec<f64> = self
            .vary
            .iter()
            .flat_map(|v| v.base.iter().copied())
            .enumerate()
            .map(|(j, b)| {
                if high[j] > low[j] {
                    ((b - low[j]) / (high[j] - low[j])).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect();
        let mut pop: Vec<Vec<f64>> = (0..np)
            .map(|i| {
                if i == 0 {
                    base.clone()
                } else {
                    (0..d).map(|_| rng.uniform()).collect()
                }
            })
            .collect();
        let Some(first) = run(&pop, &mut out) else { return out };
        let mut scores: Vec<Score> = first.iter().map(score).collect();
        let best_of = |s: &[Score]| (0..s.len()).fold(0, |b, i| if s[i].better(&s[b]) { i } else { b });
        let mut best = best_of(&scores);
        out.history.push((out.rows.len(), scores[best].feasible_objective()));

        // differential evolution until the polish's reserve
        let mut generation = 1u64;
        while out.rows.len() + np <= budget - reserve {
            let mut rng = Stream::new(seed, generation);
            let f = 0.5 + 0.5 * rng.uniform();
            let trials: Vec<Vec<f64>> = (0..np)
                .map(|i| {
                    let pick = |rng: &mut Stream, not: &[usize]| loop {
                        let r = (rng.uniform() * np as f64) as usize % np;
                        if !not.contains(&r) {
                            break r;
                        }
                    };
                    let r1 = pick(&mut rng, &[i, best]);
                    let r2 = pick(&mut rng, &[i, best, r1]);
                    let jrand = (rng.uniform() * d as f64) as usize % d;
                    (0..d)
                        .map(|j| {
                            let cross = rng.uniform() < 0.9 || j == jrand;
                            if !cross {
                                return pop[i][j];
                            }
                            let v = pop[i][j] + f * (pop[best][j] - pop[i][j]) + f * (pop[r1][j] - pop[r2][j]);
                            // outside the bounds: halfway between the parent and the bound
                            if v < 0.0 {
                                0.5 * pop[i][j]
                            } else if v > 1.0 {
                                0.5 * (pop[i][j] + 1.0)
                            } else {
                                v
                            }
                        })
                        .collect()
                })
                .collect();
            let Some(rows) = run(&trials, &mut out) else { return out };
            for (i, (t, r)) in trials.into_iter().zip(&rows).enumerate() {
                let s = score(r);
                if !scores[i].better(&s) {
                    pop[i] = t;
                    scores[i] = s;
                }
            }
            best = best_of(&scores);
            out.history.push((out.rows.len(), scores[best].feasible_objective()));
            generation += 1;
        }

        // compass search from the best point: ± the step along each
        // coordinate, the best improving neighbour taken, else the step halved
        let mut here = pop[best].clone();
        let mut here_score = scores[best];
        let mut step = 0.05;
        while step >= FINEST && out.rows.len() + 2 * d <= budget {
            let neighbours: Vec<Vec<f64>> = (0..2 * d)
                .map(|k| {
                    let mut u = here.clone();
                    let j = k / 2;
                    u[j] = (u[j] + if k % 2 == 0 { step } else { -step }).clamp(0.0, 1.0);
                    u
                })
                .collect();
            let Some(rows) = run(&neighbours, &mut out) else {
                return out;
            };
            let scored: Vec<Score> = rows.iter().map(score).collect();
            let k = best_of(&scored);
            if scored[k].better(&here_score) && neighbours[k] != here {
                here = neighbours[k].clone();
                here_score = scored[k];
            } else {
                step *= 0.5;
            }
            out.history.push((out.rows.len(), here_score.feasible_objective()));
        }
        out.converged = step < FINEST;
        out
    }

    /// The varied elements' bounds, in column order (a normal spread has
    /// none: refused for `optimise` when the study is read).
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let (mut low, mut high) = (Vec::new(), Vec::new());
        for v in &self.vary {
            match &v.spread {
                Spread::Bounds { low: l, high: h } => {
                    low.extend(l);
                    high.extend(h);
                }
                Spread::Normal { .. } => {
                    low.extend(&v.base);
                    high.extend(&v.base);
                }
            }
        }
        (low, high)
    }
}

/// A row as the search ranks it (Deb's rules): any feasible row beats any
/// infeasible one; feasible rows by their objective; infeasible ones by
/// how far they miss their constraints (relative to each limit; a refused
/// description or a metric that is not finite misses by infinity).
#[derive(Debug, Clone, Copy)]
struct Score {
    objective: f64,
    violation: f64,
}

impl Score {
    fn of(study: &Study, r: &Row, objective: usize) -> Score {
        if r.metrics.iter().any(|m| !m.is_finite()) {
            return Score {
                objective: f64::INFINITY,
                violation: f64::INFINITY,
            };
        }
        let mut violation = 0.0;
        for c in &study.constraints {
            let v = r.metrics[c.metric];
            if let Some(hi) = c.max
                && v > hi
            {
                violation += (v - hi) / hi.abs().max(f64::MIN_POSITIVE);
            }
            if let Some(lo) = c.min
                && v < lo
            {
                violation += (lo - v) / lo.abs().max(f64::MIN_POSITIVE);
            }
        }
        Score {
            objective: r.metrics[objective],
            violation,
        }
    }

    /// Whether `self` ranks strictly before `other`.
    fn better(&self, other: &Score) -> bool {
        match (self.violation == 0.0, other.violation == 0.0) {
            (true, true) => self.objective < other.objective,
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.violation < other.violation,
        }
    }

    fn feasible_objective(&self) -> f64 {
        if self.violation == 0.0 {
            self.objective
        } else {
            f64::NAN
        }
    }
}
