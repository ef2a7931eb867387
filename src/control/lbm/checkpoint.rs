//! What [`LbmControl`] carries from one force update to the next, to save and restore a run.
//!
//! The forces themselves are held in the solver's force field (saved with the solver,
//! [`crate::lbm::checkpoint`]); the control layer keeps which blocks the last update reached
//! (they get gravity back when the next update no longer reaches them), which of those it
//! forced, and its counters. Control sets are functions of time, evaluated afresh at every
//! update, so they need no saving.

use super::LbmControl;

/// The held state, borrowed for saving or given back to [`LbmControl::restore_held`].
#[derive(Clone, Copy, Debug)]
pub struct HeldState<'a> {
    /// Blocks reached by the last update, in the order it listed them.
    pub active: &'a [u32],
    /// Per lattice block: 1 when its cells hold control forces, else 0.
    pub forced: &'a [u8],
    /// Updates so far, and the high-pass energy of the last one and its running mean.
    pub updates: u64,
    pub high_pass_energy: f64,
    pub high_pass_energy_mean: f64,
}

impl LbmControl {
    /// Lattice blocks of the raster (the length of [`HeldState::forced`]).
    pub fn block_count(&self) -> usize {
        self.held.len()
    }

    /// The reached blocks of the last update (`active`) and the forced flags, written into
    /// `forced` as bytes (it is resized to [`block_count`](Self::block_count)).
    pub fn held<'a>(&'a self, forced: &'a mut Vec<u8>) -> HeldState<'a> {
        forced.clear();
        forced.extend(self.held.iter().map(|&rows| u8::from(rows != 0)));
        HeldState {
            active: &self.active,
            forced,
            updates: self.stats.updates,
            high_pass_energy: self.stats.high_pass_energy,
            high_pass_energy_mean: self.stats.high_pass_energy_mean,
        }
    }

    /// Continue from a saved held state.
    ///
    /// # Errors
    /// A message when the state does not fit this raster (another lattice or block count).
    pub fn restore_held(&mut self, s: &HeldState) -> Result<(), String> {
        let blocks = self.held.len();
        if s.forced.len() != blocks {
            return Err(format!(
                "the saved control state has {} blocks, this lattice {blocks}",
                s.forced.len()
            ));
        }
        if let Some(&b) = s.active.iter().find(|&&b| b as usize >= blocks) {
            return Err(format!("the saved control state names block {b} of {blocks}"));
        }
        self.active.clear();
        self.active.extend_from_slice(s.active);
        // which rows held forces is not saved: a forced block counts all its rows
        for (d, &f) in self.held.iter_mut().zip(s.forced) {
            *d = if f != 0 { u64::MAX } else { 0 };
        }
        self.stats.updates = s.updates;
        self.stats.high_pass_energy = s.high_pass_energy;
        self.stats.high_pass_energy_mean = s.high_pass_energy_mean;
        Ok(())
    }
}
