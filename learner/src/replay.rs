//! The replay buffer: preallocated structure of arrays, a ring of `capacity` transitions,
//! uniform sampling from a seeded RNG; tensors are built only when a batch is drawn.

use candle_core::{Device, Tensor};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// A minibatch as tensors: `obs`, `next_obs` `[B, obs_dim]`, `actions` `[B, act_dim]`,
/// `rewards`, `terminated` `[B, 1]` (terminated is 1.0 where the episode ended by termination).
pub struct Batch {
    pub obs: Tensor,
    pub actions: Tensor,
    pub rewards: Tensor,
    pub next_obs: Tensor,
    pub terminated: Tensor,
}

/// The buffer.
#[derive(Clone, Debug)]
pub struct ReplayBuffer {
    pub obs_dim: usize,
    pub act_dim: usize,
    pub capacity: usize,
    /// Transitions held (at most `capacity`).
    pub len: usize,
    /// Next slot to write.
    pub pos: usize,
    pub obs: Vec<f32>,
    pub next_obs: Vec<f32>,
    pub actions: Vec<f32>,
    pub rewards: Vec<f32>,
    pub terminated: Vec<f32>,
    pub rng: Pcg64Mcg,
    scratch: Scratch,
}

#[derive(Clone, Debug, Default)]
struct Scratch {
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<f32>,
}

impl ReplayBuffer {
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize, seed: u64) -> Self {
        Self {
            obs_dim,
            act_dim,
            capacity,
            len: 0,
            pos: 0,
            obs: vec![0.0; capacity * obs_dim],
            next_obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * act_dim],
            rewards: vec![0.0; capacity],
            terminated: vec![0.0; capacity],
            rng: Pcg64Mcg::seed_from_u64(seed),
            scratch: Scratch::default(),
        }
    }

    /// Stores one transition, overwriting the oldest when full.
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], terminated: bool) {
        let (i, o, a) = (self.pos, self.obs_dim, self.act_dim);
        self.obs[i * o..(i + 1) * o].copy_from_slice(obs);
        self.next_obs[i * o..(i + 1) * o].copy_from_slice(next_obs);
        self.actions[i * a..(i + 1) * a].copy_from_slice(action);
        self.rewards[i] = reward;
        self.terminated[i] = if terminated { 1.0 } else { 0.0 };
        self.pos = (self.pos + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Appends a whole batch (as the learner receives them), with one bulk copy per array
    /// and ring segment.
    pub fn push_batch(&mut self, v: &geonav_common::wire::message::ExperienceView<'_>) {
        let (o, a) = (self.obs_dim, self.act_dim);
        debug_assert!(v.obs_dim == o && v.act_dim == a);
        let mut done = 0;
        while done < v.len() {
            let n = (v.len() - done).min(self.capacity - self.pos);
            let (i, j) = (self.pos, done);
            self.obs[i * o..(i + n) * o].copy_from_slice(&v.obs[j * o..(j + n) * o]);
            self.next_obs[i * o..(i + n) * o].copy_from_slice(&v.next_obs[j * o..(j + n) * o]);
            self.actions[i * a..(i + n) * a].copy_from_slice(&v.actions[j * a..(j + n) * a]);
            self.rewards[i..i + n].copy_from_slice(&v.rewards[j..j + n]);
            for (d, t) in self.terminated[i..i + n].iter_mut().zip(&v.terminated[j..j + n]) {
                *d = *t as f32;
            }
            self.pos = (self.pos + n) % self.capacity;
            self.len = (self.len + n).min(self.capacity);
            done += n;
        }
    }

    /// Draws `batch` transitions uniformly with replacement (the buffer must not be empty).
    pub fn sample(&mut self, batch: usize) -> candle_core::Result<Batch> {
        if self.len == 0 {
            candle_core::bail!("cannot sample from an empty replay buffer");
        }
        let (o, a) = (self.obs_dim, self.act_dim);
        let s = &mut self.scratch;
        for v in [&mut s.obs, &mut s.next_obs, &mut s.actions, &mut s.rewards, &mut s.terminated] {
            v.clear();
        }
        for _ in 0..batch {
            let i = self.rng.random_range(0..self.len);
            s.obs.extend_from_slice(&self.obs[i * o..(i + 1) * o]);
            s.next_obs.extend_from_slice(&self.next_obs[i * o..(i + 1) * o]);
            s.actions.extend_from_slice(&self.actions[i * a..(i + 1) * a]);
            s.rewards.push(self.rewards[i]);
            s.terminated.push(self.terminated[i]);
        }
        let dev = Device::Cpu;
        Ok(Batch {
            obs: Tensor::from_slice(&s.obs, (batch, o), &dev)?,
            actions: Tensor::from_slice(&s.actions, (batch, a), &dev)?,
            rewards: Tensor::from_slice(&s.rewards, (batch, 1), &dev)?,
            next_obs: Tensor::from_slice(&s.next_obs, (batch, o), &dev)?,
            terminated: Tensor::from_slice(&s.terminated, (batch, 1), &dev)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_around_and_samples_only_what_it_holds() {
        let mut rb = ReplayBuffer::new(2, 1, 3, 7);
        for k in 0..5 {
            let v = k as f32;
            rb.push(&[v, v], &[v], v, &[v + 1.0, v + 1.0], k == 4);
        }
        assert_eq!((rb.len, rb.pos), (3, 2));
        let b = rb.sample(64).unwrap();
        let r = b.rewards.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert!(r.iter().all(|v| [2.0, 3.0, 4.0].contains(v)), "{r:?}");
        let t = b.terminated.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let o = b.obs.to_vec2::<f32>().unwrap();
        for ((rv, tv), ov) in r.iter().zip(&t).zip(&o) {
            assert_eq!(*tv == 1.0, *rv == 4.0);
            assert_eq!(ov[0], *rv);
        }
    }

    #[test]
    fn a_pushed_batch_equals_its_transitions_pushed_one_by_one_across_the_wrap() {
        let batch = geonav_common::wire::message::ExperienceBatch {
            obs_dim: 2,
            act_dim: 1,
            obs: (0..10).map(|x| x as f32).collect(),
            actions: (0..5).map(|x| x as f32 / 10.0).collect(),
            rewards: (0..5).map(|x| -(x as f32)).collect(),
            next_obs: (10..20).map(|x| x as f32).collect(),
            terminated: vec![0, 1, 0, 0, 1],
        };
        let (mut bulk, mut single) = (ReplayBuffer::new(2, 1, 4, 1), ReplayBuffer::new(2, 1, 4, 1));
        bulk.push(&[9.0, 9.0], &[0.0], 0.0, &[9.0, 9.0], false);
        single.push(&[9.0, 9.0], &[0.0], 0.0, &[9.0, 9.0], false);
        bulk.push_batch(&batch.view());
        for i in 0..5 {
            single.push(
                &batch.obs[2 * i..2 * i + 2],
                &batch.actions[i..i + 1],
                batch.rewards[i],
                &batch.next_obs[2 * i..2 * i + 2],
                batch.terminated[i] == 1,
            );
        }
        assert_eq!(
            (bulk.obs, bulk.next_obs, bulk.actions, bulk.rewards, bulk.terminated, bulk.pos, bulk.len),
            (single.obs, single.next_obs, single.actions, single.rewards, single.terminated, single.pos, single.len)
        );
    }

    #[test]
    fn the_same_seed_samples_the_same_batches() {
        let fill = |seed| {
            let mut rb = ReplayBuffer::new(1, 1, 100, seed);
            for k in 0..100 {
                rb.push(&[k as f32], &[0.0], k as f32, &[0.0], false);
            }
            rb.sample(16).unwrap().rewards.flatten_all().unwrap().to_vec1::<f32>().unwrap()
        };
        assert_eq!(fill(1), fill(1));
        assert_ne!(fill(1), fill(2));
    }
}
