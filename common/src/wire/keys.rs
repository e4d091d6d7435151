//! The key space, defined once: `geonav/<run>/{exp,policy,teacher,stats,ctl,alive}/<region>/<id>`.
//! zenoh key expressions and iceoryx2 service names are the same strings, so two runs on one
//! machine (different `<run>`) never see each other's traffic on either transport.
//!
//! `<id>` is an actor's index (`0`, `1`, ...) or a role name (`learner`, `supervisor`,
//! `distiller`). On iceoryx2 every sender of a channel and region meets in one service, named
//! by the subscription string (`geonav/<run>/exp/A/*`); `alive` keys are zenoh liveliness
//! tokens and iceoryx2 node names.

use std::fmt;

use super::message::Role;

/// What a key carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Experience batches, actor -> learner.
    Exp,
    /// Policy weights, learner -> actors.
    Policy,
    /// A region's final teacher, learner -> distiller.
    Teacher,
    /// Episode statistics, actor -> learner and supervisor.
    Stats,
    /// Control (credits, stop), learner or supervisor -> actors; join, actor -> learner.
    Ctl,
    /// Liveliness: one token (zenoh) or node name (iceoryx2) per live process.
    Alive,
}

/// Every channel.
pub const CHANNELS: [Channel; 6] = [Channel::Exp, Channel::Policy, Channel::Teacher, Channel::Stats, Channel::Ctl, Channel::Alive];

impl Channel {
    pub fn as_str(self) -> &'static str {
        match self {
            Channel::Exp => "exp",
            Channel::Policy => "policy",
            Channel::Teacher => "teacher",
            Channel::Stats => "stats",
            Channel::Ctl => "ctl",
            Channel::Alive => "alive",
        }
    }
}

/// A name that is not a valid key segment.
#[derive(Debug, thiserror::Error)]
#[error("{what} {name:?} must be 1-64 ASCII letters, digits, '-' or '_'")]
pub struct KeyError {
    pub what: &'static str,
    pub name: String,
}

fn segment(what: &'static str, name: &str) -> Result<(), KeyError> {
    let ok = !name.is_empty() && name.len() <= 64 && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok { Ok(()) } else { Err(KeyError { what, name: name.to_string() }) }
}

/// The keys of one run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeySpace {
    run: String,
}

/// One key: channel, region, and sender id (`*` in a subscription matches every id).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Key {
    pub run: String,
    pub channel: Channel,
    pub region: String,
    pub id: String,
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "geonav/{}/{}/{}/{}", self.run, self.channel.as_str(), self.region, self.id)
    }
}

impl KeySpace {
    pub fn new(run: &str) -> Result<Self, KeyError> {
        segment("run name", run)?;
        Ok(Self { run: run.to_string() })
    }

    pub fn run(&self) -> &str {
        &self.run
    }

    /// The key of sender `id` of `region` on `channel`.
    pub fn key(&self, channel: Channel, region: &str, id: &str) -> Result<Key, KeyError> {
        segment("region", region)?;
        segment("id", id)?;
        Ok(Key { run: self.run.clone(), channel, region: region.to_string(), id: id.to_string() })
    }

    /// Every sender of `region` on `channel` (a zenoh subscription).
    pub fn all_senders(&self, channel: Channel, region: &str) -> Result<String, KeyError> {
        segment("region", region)?;
        Ok(format!("geonav/{}/{}/{}/*", self.run, channel.as_str(), region))
    }

    /// The id segment of a role's process: an actor's index, or the role's name.
    pub fn peer_id(role: Role, index: u32) -> String {
        match role {
            Role::Actor => index.to_string(),
            Role::Learner => "learner".into(),
            Role::Distiller => "distiller".into(),
            Role::Supervisor => "supervisor".into(),
        }
    }

    /// Parses a key of this run back into its parts (`None` for anything else).
    pub fn parse(&self, key: &str) -> Option<Key> {
        let mut parts = key.split('/');
        let (root, run, channel, region, id) = (parts.next()?, parts.next()?, parts.next()?, parts.next()?, parts.next()?);
        if root != "geonav" || run != self.run || parts.next().is_some() {
            return None;
        }
        let channel = CHANNELS.into_iter().find(|c| c.as_str() == channel)?;
        self.key(channel, region, id).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_have_the_documented_form_and_parse_back() {
        let ks = KeySpace::new("run-7").unwrap();
        let k = ks.key(Channel::Exp, "A", "3").unwrap();
        assert_eq!(k.to_string(), "geonav/run-7/exp/A/3");
        assert_eq!(ks.parse("geonav/run-7/exp/A/3"), Some(k));
        assert_eq!(ks.all_senders(Channel::Policy, "B").unwrap(), "geonav/run-7/policy/B/*");
        assert_eq!(KeySpace::new("run-8").unwrap().parse("geonav/run-7/exp/A/3"), None, "another run's key");
        assert_eq!(ks.parse("geonav/run-7/exp/A/3/extra"), None);
        assert_eq!(ks.parse("geonav/run-7/bogus/A/3"), None);
    }

    #[test]
    fn segments_that_would_break_the_key_space_are_refused() {
        assert!(KeySpace::new("a/b").is_err());
        assert!(KeySpace::new("").is_err());
        let ks = KeySpace::new("r").unwrap();
        assert!(ks.key(Channel::Stats, "A*", "0").is_err());
        assert!(ks.key(Channel::Stats, "A", "**").is_err());
    }
}
