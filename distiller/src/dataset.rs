//! A region's dataset D_k: states visited by the student in region k, each with teacher k's
//! action. Bounded: a ring that drops the oldest states.

use rand::RngExt;

/// States and their teacher actions, as flat rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    pub obs_dim: usize,
    pub act_dim: usize,
    pub capacity: usize,
    pub obs: Vec<f32>,
    pub actions: Vec<f32>,
    /// The next row to overwrite once full.
    pub next: usize,
}

impl Dataset {
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize) -> Self {
        Self { obs_dim, act_dim, capacity, obs: Vec::new(), actions: Vec::new(), next: 0 }
    }

    pub fn len(&self) -> usize {
        self.actions.len() / self.act_dim
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    pub fn push(&mut self, obs: &[f32], action: &[f32]) {
        if self.len() < self.capacity {
            self.obs.extend_from_slice(obs);
            self.actions.extend_from_slice(action);
        } else {
            let (o, a, i) = (self.obs_dim, self.act_dim, self.next);
            self.obs[i * o..(i + 1) * o].copy_from_slice(obs);
            self.actions[i * a..(i + 1) * a].copy_from_slice(action);
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// `batch` rows drawn uniformly with replacement (the dataset must not be empty).
    pub fn sample<R: rand::Rng>(&self, batch: usize, rng: &mut R) -> (Vec<f32>, Vec<f32>) {
        let (o, a, n) = (self.obs_dim, self.act_dim, self.len());
        let mut obs = Vec::with_capacity(batch * o);
        let mut act = Vec::with_capacity(batch * a);
        for _ in 0..batch {
            let i = rng.random_range(0..n);
            obs.extend_from_slice(&self.obs[i * o..(i + 1) * o]);
            act.extend_from_slice(&self.actions[i * a..(i + 1) * a]);
        }
        (obs, act)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_dataset_drops_its_oldest_rows() {
        let mut d = Dataset::new(1, 1, 3);
        for i in 0..5 {
            d.push(&[i as f32], &[-(i as f32)]);
        }
        assert_eq!((d.len(), d.obs.clone()), (3, vec![3.0, 4.0, 2.0]));
        assert_eq!(d.actions, vec![-3.0, -4.0, -2.0]);
    }
}
