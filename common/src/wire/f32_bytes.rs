//! `Vec<f32>` on the wire as one length-prefixed run of little-endian bytes (serde's bytes),
//! instead of serde's sequence of separately encoded floats. Experience batches and policy
//! weights are almost all floats: per-element encoding and decoding took about 30% of the CPU
//! of a zenoh transfer (`perf` of `geonav bench transport --backend zenoh`); as bytes it is one
//! copy each way. Used as `#[serde(with = "f32_bytes")]`.

use serde::de::{Error, Visitor};
use serde::{Deserializer, Serializer};

/// Writes the floats as their little-endian bytes.
pub fn serialize<S: Serializer>(values: &[f32], s: S) -> Result<S::Ok, S::Error> {
    if cfg!(target_endian = "little") {
        s.serialize_bytes(bytemuck::cast_slice(values))
    } else {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        s.serialize_bytes(&bytes)
    }
}

/// Reads floats written by [`serialize`]; a byte count that is not a multiple of 4 is an error.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f32>, D::Error> {
    d.deserialize_bytes(FloatBytes)
}

struct FloatBytes;

impl<'de> Visitor<'de> for FloatBytes {
    type Value = Vec<f32>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("little-endian f32 bytes")
    }

    fn visit_bytes<E: Error>(self, bytes: &[u8]) -> Result<Vec<f32>, E> {
        if !bytes.len().is_multiple_of(4) {
            return Err(E::custom(format!("{} bytes of f32 values: not a multiple of 4", bytes.len())));
        }
        Ok(bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
    }

    fn visit_byte_buf<E: Error>(self, bytes: Vec<u8>) -> Result<Vec<f32>, E> {
        self.visit_bytes(&bytes)
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Floats {
        #[serde(with = "super")]
        v: Vec<f32>,
    }

    fn wire() -> bincode::config::Configuration<bincode::config::LittleEndian, bincode::config::Varint, bincode::config::Limit<1024>> {
        bincode::config::standard().with_limit::<1024>()
    }

    #[test]
    fn round_trips_every_bit_pattern_class() {
        let x = Floats { v: vec![0.0, -0.0, 1.5, -3.25e-39, f32::MAX, f32::MIN_POSITIVE, 7.0] };
        let bytes = bincode::serde::encode_to_vec(&x, wire()).unwrap();
        // A one-byte length prefix (28 bytes), then the raw bytes.
        assert_eq!(bytes.len(), 1 + 4 * x.v.len());
        assert_eq!(&bytes[1..5], &0.0f32.to_le_bytes());
        let (back, _): (Floats, usize) = bincode::serde::decode_from_slice(&bytes, wire()).unwrap();
        assert_eq!(back.v.iter().map(|f| f.to_bits()).collect::<Vec<_>>(), x.v.iter().map(|f| f.to_bits()).collect::<Vec<_>>());
    }

    #[test]
    fn a_ragged_byte_count_is_an_error() {
        // Length 5, then five bytes.
        let bytes = [5u8, 0, 0, 128, 63, 1];
        let r: Result<(Floats, usize), _> = bincode::serde::decode_from_slice(&bytes, wire());
        assert!(r.unwrap_err().to_string().contains("multiple of 4"));
    }

    #[test]
    fn a_hostile_length_prefix_is_refused_by_the_limit() {
        // Length 2^32 (varint 253 + u64), far over the 1024-byte limit.
        let mut bytes = vec![253u8];
        bytes.extend_from_slice(&(1u64 << 32).to_le_bytes());
        let r: Result<(Floats, usize), _> = bincode::serde::decode_from_slice(&bytes, wire());
        assert!(r.is_err());
    }
}
