//! The dynamics behind an instance: one [`Dynamics`] per [`ModelKind`],
//! assembled from the parameters at exit-initialization. Co-simulation
//! steps it (exact for its input hold), model exchange reads and writes its
//! continuous states; the instance never needs to know which model it runs.

use crate::variables::{ModelKind, Params};
use isolator_model::Error;
use isolator_model::dynamics::Dynamics;

pub use isolator_model::dynamics::Saved as EngineState;

pub use fmu_schema::variables::which;

/// The assembled model of one instance.
pub struct Engine {
    /// The model, co-simulation and model exchange alike.
    pub dynamics: Box<dyn Dynamics>,
}

impl Clone for Engine {
    fn clone(&self) -> Self {
        Engine {
            dynamics: self.dynamics.boxed(),
        }
    }
}

impl Engine {
    /// Assembles the model of `kind` for `params` (its config named
    /// `name`), at rest at `t0` with inputs `u`; returns a line for the log
    /// as well.
    /// `built` is the model of `params` where the caller has it (it is
    /// not built again).
    pub fn new(
        kind: ModelKind,
        params: &Params,
        name: &str,
        t0: f64,
        u: &[f64],
        built: Option<&isolator_model::Model>,
    ) -> Result<(Engine, String), Error> {
        let (mut dynamics, log) = fmu_schema::variables::assemble(kind, params, name, t0, built)?;
        dynamics.restart(t0, u, false);
        Ok((Engine { dynamics }, log))
    }

    /// The same model restarted at rest at `t0` with inputs `u` (or, for
    /// the whole system with `steady`, on its excitation's steady state).
    pub fn restarted(&self, t0: f64, u: &[f64], steady: bool) -> Engine {
        let mut e = self.clone();
        e.dynamics.restart(t0, u, steady);
        e
    }

    /// Time, s.
    pub fn time(&self) -> f64 {
        self.dynamics.time()
    }

    /// Sets the time to `t` (the master's communication point, or the
    /// integrator's time) without changing the state.
    pub fn set_time(&mut self, t: f64) {
        self.dynamics.set_time(t);
    }

    /// The state to store.
    pub fn state(&mut self) -> EngineState {
        self.dynamics.save()
    }

    /// Restores a stored state.
    pub fn set_state(&mut self, state: &EngineState) -> Result<(), Error> {
        self.dynamics.restore(state)
    }
}
