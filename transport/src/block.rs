//! The experience block: one batch of transitions as a flat `#[repr(C)]` struct, so an actor
//! writes it in place into a loaned iceoryx2 sample and the learner reads it in place (no
//! serialisation, no copy on the way). The zenoh backend fills the same struct on the heap
//! and encodes it.

use geonav_common::observation::MAX_OBS_DIM;
use geonav_common::wire::codec::MAX_REGION_LEN;
use geonav_common::wire::message::{ExperienceView, Header, Role, Sender};
use iceoryx2::prelude::ZeroCopySend;

/// Transitions per block, at most.
pub const BLOCK_CAPACITY: usize = 256;
/// Action dimensions a block holds, at most.
pub const MAX_ACT_DIM: usize = 2;

/// One batch. Header fields mirror [`Header`]; rows `0..len` of the arrays are the payload,
/// packed with strides `obs_dim` and `act_dim`.
#[derive(Debug, ZeroCopySend, bytemuck::Zeroable)]
#[repr(C)]
pub struct ExperienceBlock {
    pub magic: u32,
    pub version: u16,
    pub role: u8,
    pub region_len: u8,
    pub run_id: u64,
    pub sender_index: u32,
    pub len: u32,
    pub obs_dim: u32,
    pub act_dim: u32,
    pub incarnation: u64,
    pub seq: u64,
    pub policy_version: u64,
    pub sent_ns: u64,
    pub region: [u8; MAX_REGION_LEN],
    pub obs: [f32; BLOCK_CAPACITY * MAX_OBS_DIM],
    pub next_obs: [f32; BLOCK_CAPACITY * MAX_OBS_DIM],
    pub actions: [f32; BLOCK_CAPACITY * MAX_ACT_DIM],
    pub rewards: [f32; BLOCK_CAPACITY],
    pub terminated: [u8; BLOCK_CAPACITY],
}

/// Refuses dimensions a block cannot hold.
pub fn check_dims(obs_dim: usize, act_dim: usize) -> Result<(), crate::TransportError> {
    if obs_dim == 0 || obs_dim > MAX_OBS_DIM || act_dim == 0 || act_dim > MAX_ACT_DIM {
        return Err(crate::TransportError::Name(format!(
            "experience of obs_dim {obs_dim} / act_dim {act_dim}: blocks hold 1..={MAX_OBS_DIM} and 1..={MAX_ACT_DIM}"
        )));
    }
    Ok(())
}

fn role_code(role: Role) -> u8 {
    match role {
        Role::Actor => 0,
        Role::Learner => 1,
        Role::Distiller => 2,
        Role::Supervisor => 3,
    }
}

/// Why a block's header cannot be read (it came from shared memory: anything is possible).
#[derive(Debug, PartialEq, Eq)]
pub enum BlockDefect {
    Role(u8),
    Region,
    Shape(String),
}

impl ExperienceBlock {
    /// Starts an empty batch of `obs_dim` / `act_dim` transitions.
    pub fn reset(&mut self, obs_dim: usize, act_dim: usize) {
        assert!(obs_dim <= MAX_OBS_DIM && act_dim <= MAX_ACT_DIM, "block holds obs_dim <= {MAX_OBS_DIM}, act_dim <= {MAX_ACT_DIM}");
        self.len = 0;
        self.obs_dim = obs_dim as u32;
        self.act_dim = act_dim as u32;
    }

    pub fn len(&self) -> usize {
        self.len as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn is_full(&self) -> bool {
        self.len as usize >= BLOCK_CAPACITY
    }

    /// Appends one transition (the block must not be full; slices must have the block's
    /// dimensions).
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], terminated: bool) {
        let (i, o, a) = (self.len as usize, self.obs_dim as usize, self.act_dim as usize);
        assert!(i < BLOCK_CAPACITY, "experience block is full");
        self.obs[i * o..(i + 1) * o].copy_from_slice(obs);
        self.next_obs[i * o..(i + 1) * o].copy_from_slice(next_obs);
        self.actions[i * a..(i + 1) * a].copy_from_slice(action);
        self.rewards[i] = reward;
        self.terminated[i] = terminated as u8;
        self.len += 1;
    }

    /// Appends the transitions of `v` (same dimensions) with one bulk copy per array; returns
    /// how many fitted.
    pub fn extend_from(&mut self, v: &ExperienceView<'_>) -> usize {
        let (i, o, a) = (self.len as usize, self.obs_dim as usize, self.act_dim as usize);
        assert!(v.obs_dim == o && v.act_dim == a, "experience of other dimensions");
        let n = v.len().min(BLOCK_CAPACITY - i);
        self.obs[i * o..(i + n) * o].copy_from_slice(&v.obs[..n * o]);
        self.next_obs[i * o..(i + n) * o].copy_from_slice(&v.next_obs[..n * o]);
        self.actions[i * a..(i + n) * a].copy_from_slice(&v.actions[..n * a]);
        self.rewards[i..i + n].copy_from_slice(&v.rewards[..n]);
        self.terminated[i..i + n].copy_from_slice(&v.terminated[..n]);
        self.len += n as u32;
        n
    }

    /// Writes the envelope.
    pub fn stamp(&mut self, h: &Header) {
        let region = h.sender.region.as_bytes();
        let n = region.len().min(MAX_REGION_LEN);
        self.magic = h.magic;
        self.version = h.version;
        self.role = role_code(h.sender.role);
        self.region_len = n as u8;
        self.region[..n].copy_from_slice(&region[..n]);
        self.run_id = h.run_id;
        self.sender_index = h.sender.index;
        self.incarnation = h.incarnation;
        self.seq = h.seq;
        self.policy_version = h.policy_version;
        self.sent_ns = h.sent_ns;
    }

    /// Reads the envelope back (validation of its values is the codec's).
    pub fn header(&self) -> Result<Header, BlockDefect> {
        let role = match self.role {
            0 => Role::Actor,
            1 => Role::Learner,
            2 => Role::Distiller,
            3 => Role::Supervisor,
            r => return Err(BlockDefect::Role(r)),
        };
        let n = self.region_len as usize;
        let region = std::str::from_utf8(self.region.get(..n).ok_or(BlockDefect::Region)?).map_err(|_| BlockDefect::Region)?;
        Ok(Header {
            magic: self.magic,
            version: self.version,
            run_id: self.run_id,
            sender: Sender { role, region: region.to_string(), index: self.sender_index },
            incarnation: self.incarnation,
            seq: self.seq,
            policy_version: self.policy_version,
            sent_ns: self.sent_ns,
        })
    }

    /// The payload as slices, bounds-checked against the block's capacity.
    pub fn view(&self) -> Result<ExperienceView<'_>, BlockDefect> {
        let (n, o, a) = (self.len as usize, self.obs_dim as usize, self.act_dim as usize);
        if n > BLOCK_CAPACITY || o > MAX_OBS_DIM || a > MAX_ACT_DIM {
            return Err(BlockDefect::Shape(format!("len {n}, obs_dim {o}, act_dim {a} exceed the block")));
        }
        Ok(ExperienceView {
            obs_dim: o,
            act_dim: a,
            obs: &self.obs[..n * o],
            actions: &self.actions[..n * a],
            rewards: &self.rewards[..n],
            next_obs: &self.next_obs[..n * o],
            terminated: &self.terminated[..n],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geonav_common::wire::message::{MAGIC, WIRE_VERSION, run_id};

    #[test]
    fn a_block_round_trips_its_header_and_rows() {
        let mut b: Box<ExperienceBlock> = bytemuck::zeroed_box();
        b.reset(3, 2);
        b.push(&[1.0, 2.0, 3.0], &[0.5, -0.5], 7.0, &[4.0, 5.0, 6.0], true);
        b.push(&[4.0, 5.0, 6.0], &[0.1, 0.2], -1.0, &[7.0, 8.0, 9.0], false);
        let h = Header {
            magic: MAGIC,
            version: WIRE_VERSION,
            run_id: run_id("r"),
            sender: Sender { role: Role::Actor, region: "unknown".into(), index: 5 },
            incarnation: 9,
            seq: 4,
            policy_version: 12,
            sent_ns: 77,
        };
        b.stamp(&h);
        assert_eq!(b.header().unwrap(), h);
        let v = b.view().unwrap();
        assert_eq!(
            (v.len(), v.obs, v.actions, v.rewards, v.terminated),
            (2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0][..], &[0.5, -0.5, 0.1, 0.2][..], &[7.0, -1.0][..], &[1u8, 0][..])
        );
        let mut c: Box<ExperienceBlock> = bytemuck::zeroed_box();
        c.reset(3, 2);
        assert_eq!(c.extend_from(&v), 2);
        assert_eq!(c.view().unwrap().obs, v.obs);
    }

    #[test]
    fn a_corrupt_block_is_refused_not_read_out_of_bounds() {
        let mut b: Box<ExperienceBlock> = bytemuck::zeroed_box();
        b.len = 10_000;
        assert!(matches!(b.view(), Err(BlockDefect::Shape(_))));
        b.len = 1;
        b.obs_dim = 1_000;
        assert!(matches!(b.view(), Err(BlockDefect::Shape(_))));
        b.role = 9;
        assert_eq!(b.header(), Err(BlockDefect::Role(9)));
        b.role = 0;
        b.region_len = 200;
        assert_eq!(b.header(), Err(BlockDefect::Region));
    }
}
