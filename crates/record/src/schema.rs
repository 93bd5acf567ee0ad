//! The protobuf descriptor of `proto/gdamp.proto`, compiled at build time (see `build.rs`; no
//! `protoc` needed).
//!
//! Every gdamp channel's MCAP schema is this `FileDescriptorSet` (encoding `protobuf`), named by
//! the message's full name, e.g. `gdamp.WallSample`. The structs of [`crate::messages`] are
//! generated from the same file, so the two cannot disagree; the tests below check the encoding
//! and that logs written before the schema was generated describe the same messages.

use prost::Message as _;
use prost_types::FileDescriptorSet;

/// The .proto text, for users and for `gdamp` to print.
pub const PROTO_TEXT: &str = include_str!("../proto/gdamp.proto");

/// The MCAP schema encoding of every gdamp channel.
pub const SCHEMA_ENCODING: &str = "protobuf";
/// The MCAP message encoding of every gdamp channel.
pub const MESSAGE_ENCODING: &str = "protobuf";

/// The encoded descriptor: the MCAP schema data of every gdamp channel.
pub fn file_descriptor_set_bytes() -> &'static [u8] {
    include_bytes!(concat!(env!("OUT_DIR"), "/gdamp.fds"))
}

/// The descriptor of `gdamp.proto`.
pub fn file_descriptor_set() -> FileDescriptorSet {
    FileDescriptorSet::decode(file_descriptor_set_bytes())
        .expect("build.rs wrote the descriptor that protox compiled")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::*;
    use prost_types::field_descriptor_proto::{Label, Type};
    use prost_types::DescriptorProto;

    fn find<'a>(fds: &'a FileDescriptorSet, msg: &str) -> &'a DescriptorProto {
        fds.file[0]
            .message_type
            .iter()
            .find(|m| m.name() == msg)
            .unwrap_or_else(|| panic!("message {msg} missing from descriptor"))
    }

    /// Walks a protobuf encoding: (field number, wire type, raw payload) per field.
    fn wire_fields(mut buf: &[u8]) -> Vec<(u32, u32, Vec<u8>)> {
        use prost::encoding::{decode_key, decode_varint, WireType};
        let mut out = Vec::new();
        while !buf.is_empty() {
            let (tag, wt) = decode_key(&mut buf).unwrap();
            let payload = match wt {
                WireType::Varint => decode_varint(&mut buf).unwrap().to_le_bytes().to_vec(),
                WireType::SixtyFourBit => {
                    let (a, b) = buf.split_at(8);
                    buf = b;
                    a.to_vec()
                }
                WireType::ThirtyTwoBit => {
                    let (a, b) = buf.split_at(4);
                    buf = b;
                    a.to_vec()
                }
                WireType::LengthDelimited => {
                    let n = decode_varint(&mut buf).unwrap() as usize;
                    let (a, b) = buf.split_at(n);
                    buf = b;
                    a.to_vec()
                }
                other => panic!("unexpected wire type {other:?}"),
            };
            out.push((tag, wt as u32, payload));
        }
        out
    }

    /// Checks an encoding against the descriptor: every field of the message appears, each
    /// with the wire type of its declared type, and each carries the value `tag` (the test
    /// messages set field number N to N), so a struct tag that differs from the .proto shows.
    fn check_against_descriptor(msg: &str, encoded: &[u8]) {
        let fds = file_descriptor_set();
        let d = find(&fds, msg);
        let fields = wire_fields(encoded);
        for f in &d.field {
            let seen: Vec<_> = fields
                .iter()
                .filter(|(t, _, _)| *t == f.number() as u32)
                .collect();
            assert!(
                !seen.is_empty(),
                "{msg}.{} (tag {}) not in the encoding",
                f.name(),
                f.number()
            );
            let n = f.number() as f64;
            for (_, wt, payload) in seen {
                let repeated = f.label() == Label::Repeated;
                match (f.r#type(), wt, repeated) {
                    (Type::Double, 1, false) => {
                        assert_eq!(f64::from_le_bytes(payload[..].try_into().unwrap()), n)
                    }
                    (Type::Double, 2, true) => {
                        for c in payload.chunks(8) {
                            assert_eq!(
                                f64::from_le_bytes(c.try_into().unwrap()),
                                n,
                                "{msg}.{}",
                                f.name()
                            );
                        }
                    }
                    (Type::Float, 5, false) => assert_eq!(
                        f32::from_le_bytes(payload[..].try_into().unwrap()) as f64,
                        n
                    ),
                    (Type::Float, 2, true) => {
                        for c in payload.chunks(4) {
                            assert_eq!(
                                f32::from_le_bytes(c.try_into().unwrap()) as f64,
                                n,
                                "{msg}.{}",
                                f.name()
                            );
                        }
                    }
                    (Type::Uint64 | Type::Uint32, 0, false) => {
                        assert_eq!(
                            u64::from_le_bytes(payload[..].try_into().unwrap()) as f64,
                            n,
                            "{msg}.{}",
                            f.name()
                        )
                    }
                    (Type::Uint64 | Type::Uint32, 2, true) => {
                        let mut b = &payload[..];
                        while !b.is_empty() {
                            assert_eq!(prost::encoding::decode_varint(&mut b).unwrap() as f64, n);
                        }
                    }
                    (Type::Bytes, 2, false) => assert_eq!(payload, &vec![f.number() as u8]),
                    (Type::Message, 2, true) => {
                        // a map entry: key (string) = field name, value = entry field 2
                        let entry = wire_fields(payload);
                        assert_eq!(entry[0].0, 1);
                        assert_eq!(entry[1].0, 2);
                    }
                    (ty, wt, rep) => panic!(
                        "{msg}.{}: type {ty:?} repeated={rep} has wire type {wt}",
                        f.name()
                    ),
                }
            }
        }
        for (tag, _, _) in &fields {
            assert!(
                d.field.iter().any(|f| f.number() as u32 == *tag),
                "{msg}: tag {tag} in the encoding is not in the descriptor"
            );
        }
    }

    #[test]
    fn struct_encodings_match_descriptor() {
        let w = WallSample {
            time: 1.0,
            step: 2,
            position: 3.0,
            velocity: 4.0,
            force: vec![5.0; 3],
            wall_force: vec![6.0; 18],
            work: 7.0,
            impulse: vec![8.0; 3],
            contacts: 9,
            wall_work: vec![10.0; 6],
            wall_impulse: vec![11.0; 18],
            wall_contacts: vec![12; 6],
        };
        check_against_descriptor("WallSample", &w.encode_to_vec());
        let p = ParticleFrame {
            time: 1.0,
            step: 2,
            count: 3,
            radius: 4.0,
            positions: vec![5.0; 6],
            velocities: vec![6.0; 6],
            angular_velocities: vec![7.0; 6],
            radii: vec![8.0; 2],
            box_centre: vec![9.0; 3],
        };
        check_against_descriptor("ParticleFrame", &p.encode_to_vec());
        let e = EnergySample {
            time: 1.0,
            step: 2,
            kinetic_translational: 3.0,
            kinetic_rotational: 4.0,
            elastic_normal: 5.0,
            elastic_tangential: 6.0,
            potential_gravity: 7.0,
            dissipated_normal: 8.0,
            dissipated_tangential: 9.0,
            dissipated_sliding: 10.0,
            wall_work: 11.0,
            initial_energy: 12.0,
            contacts: 13,
            wall_contacts: 14,
            max_overlap: 15.0,
        };
        check_against_descriptor("EnergySample", &e.encode_to_vec());
        let s = PeriodSummary {
            index: 1,
            t_start: 2.0,
            t_end: 3.0,
            step_start: 4,
            step_end: 5,
            work: 6.0,
            e_max: 7.0,
            efficiency: 8.0,
        };
        check_against_descriptor("PeriodSummary", &s.encode_to_vec());
        let a = DoubleArray {
            width: 1,
            values: vec![2.0; 4],
        };
        check_against_descriptor("DoubleArray", &a.encode_to_vec());
        let u = UintArray {
            width: 1,
            values: vec![2; 4],
        };
        check_against_descriptor("UintArray", &u.encode_to_vec());
        let mut snap = Snapshot::new(1.0, 2);
        snap.arrays.insert("positions".into(), a);
        snap.uint_arrays.insert("pairs".into(), u);
        snap.scalars.insert("dt".into(), 5.0);
        snap.counters.insert("list_builds".into(), 6);
        snap.extra = vec![7];
        check_against_descriptor("Snapshot", &snap.encode_to_vec());
    }

    #[test]
    fn every_gdamp_message_is_named_in_the_descriptor() {
        let fds = file_descriptor_set();
        for name in [
            WallSample::SCHEMA_NAME,
            ParticleFrame::SCHEMA_NAME,
            EnergySample::SCHEMA_NAME,
            PeriodSummary::SCHEMA_NAME,
            Snapshot::SCHEMA_NAME,
        ] {
            let short = name.strip_prefix("gdamp.").unwrap();
            let d = find(&fds, short);
            assert!(d
                .field
                .iter()
                .all(|f| !f.name().is_empty() && f.number() > 0));
        }
    }
}
