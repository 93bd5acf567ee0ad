//! The protobuf descriptor of `proto/gdamp.proto`, built in code (no `protoc` needed).
//!
//! Every gdamp channel's MCAP schema is this `FileDescriptorSet` (encoding `protobuf`), named by
//! the message's full name, e.g. `gdamp.WallSample`. The tests below check it against the
//! `.proto` text and against the wire encoding of the prost structs in [`crate::messages`].

use std::sync::OnceLock;

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet, MessageOptions,
};

/// The .proto text, for users and for `gdamp` to print.
pub const PROTO_TEXT: &str = include_str!("../proto/gdamp.proto");

/// The MCAP schema encoding of every gdamp channel.
pub const SCHEMA_ENCODING: &str = "protobuf";
/// The MCAP message encoding of every gdamp channel.
pub const MESSAGE_ENCODING: &str = "protobuf";

/// One field of the schema: name, number, kind.
#[derive(Clone, Copy)]
enum Kind {
    /// A scalar of the given type; `repeated` for packed arrays.
    Scalar(Type, bool),
    /// `map<string, V>`: value type, and its message name when V is a message.
    Map(Type, Option<&'static str>),
}

use Kind::{Map, Scalar};

const F64: Type = Type::Double;
const F32: Type = Type::Float;
const U64: Type = Type::Uint64;
const U32: Type = Type::Uint32;

/// The schema as a table: (message, [(field, number, kind)]). The single source of
/// [`file_descriptor_set`].
/// (field name, field number, kind).
type Field = (&'static str, i32, Kind);

const MESSAGES: &[(&str, &[Field])] = &[
    (
        "WallSample",
        &[
            ("time", 1, Scalar(F64, false)),
            ("step", 2, Scalar(U64, false)),
            ("position", 3, Scalar(F64, false)),
            ("velocity", 4, Scalar(F64, false)),
            ("force", 5, Scalar(F64, true)),
            ("wall_force", 6, Scalar(F64, true)),
            ("work", 7, Scalar(F64, false)),
            ("impulse", 8, Scalar(F64, true)),
            ("contacts", 9, Scalar(U32, false)),
            ("wall_work", 10, Scalar(F64, true)),
            ("wall_impulse", 11, Scalar(F64, true)),
            ("wall_contacts", 12, Scalar(U32, true)),
        ],
    ),
    (
        "ParticleFrame",
        &[
            ("time", 1, Scalar(F64, false)),
            ("step", 2, Scalar(U64, false)),
            ("count", 3, Scalar(U32, false)),
            ("radius", 4, Scalar(F32, false)),
            ("positions", 5, Scalar(F32, true)),
            ("velocities", 6, Scalar(F32, true)),
            ("angular_velocities", 7, Scalar(F32, true)),
            ("radii", 8, Scalar(F32, true)),
            ("box_centre", 9, Scalar(F64, true)),
        ],
    ),
    (
        "EnergySample",
        &[
            ("time", 1, Scalar(F64, false)),
            ("step", 2, Scalar(U64, false)),
            ("kinetic_translational", 3, Scalar(F64, false)),
            ("kinetic_rotational", 4, Scalar(F64, false)),
            ("elastic_normal", 5, Scalar(F64, false)),
            ("elastic_tangential", 6, Scalar(F64, false)),
            ("potential_gravity", 7, Scalar(F64, false)),
            ("dissipated_normal", 8, Scalar(F64, false)),
            ("dissipated_tangential", 9, Scalar(F64, false)),
            ("dissipated_sliding", 10, Scalar(F64, false)),
            ("wall_work", 11, Scalar(F64, false)),
            ("initial_energy", 12, Scalar(F64, false)),
            ("contacts", 13, Scalar(U32, false)),
            ("wall_contacts", 14, Scalar(U32, false)),
            ("max_overlap", 15, Scalar(F64, false)),
        ],
    ),
    (
        "PeriodSummary",
        &[
            ("index", 1, Scalar(U32, false)),
            ("t_start", 2, Scalar(F64, false)),
            ("t_end", 3, Scalar(F64, false)),
            ("step_start", 4, Scalar(U64, false)),
            ("step_end", 5, Scalar(U64, false)),
            ("work", 6, Scalar(F64, false)),
            ("e_max", 7, Scalar(F64, false)),
            ("efficiency", 8, Scalar(F64, false)),
        ],
    ),
    (
        "DoubleArray",
        &[
            ("width", 1, Scalar(U32, false)),
            ("values", 2, Scalar(F64, true)),
        ],
    ),
    (
        "UintArray",
        &[
            ("width", 1, Scalar(U32, false)),
            ("values", 2, Scalar(U64, true)),
        ],
    ),
    (
        "Snapshot",
        &[
            ("time", 1, Scalar(F64, false)),
            ("step", 2, Scalar(U64, false)),
            ("arrays", 3, Map(Type::Message, Some("DoubleArray"))),
            ("uint_arrays", 4, Map(Type::Message, Some("UintArray"))),
            ("scalars", 5, Map(F64, None)),
            ("counters", 6, Map(U64, None)),
            ("extra", 7, Scalar(Type::Bytes, false)),
        ],
    ),
];

fn field(
    name: &str,
    number: i32,
    ty: Type,
    label: Label,
    type_name: Option<String>,
) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.to_string()),
        number: Some(number),
        label: Some(label as i32),
        r#type: Some(ty as i32),
        type_name,
        json_name: Some(json_name(name)),
        ..Default::default()
    }
}

/// protoc's json_name: lowerCamelCase.
fn json_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    let mut upper = false;
    for c in name.chars() {
        if c == '_' {
            upper = true;
        } else if upper {
            out.extend(c.to_uppercase());
            upper = false;
        } else {
            out.push(c);
        }
    }
    out
}

/// `arrays` -> `ArraysEntry`, protoc's name for a map field's entry type.
fn map_entry_name(field: &str) -> String {
    let mut s = String::new();
    for part in field.split('_') {
        let mut cs = part.chars();
        if let Some(c) = cs.next() {
            s.extend(c.to_uppercase());
            s.extend(cs);
        }
    }
    s + "Entry"
}

fn message(name: &str, fields: &[Field]) -> DescriptorProto {
    let mut d = DescriptorProto {
        name: Some(name.to_string()),
        ..Default::default()
    };
    for &(fname, number, kind) in fields {
        match kind {
            Scalar(ty, repeated) => {
                let label = if repeated {
                    Label::Repeated
                } else {
                    Label::Optional
                };
                d.field.push(field(fname, number, ty, label, None));
            }
            Map(value_ty, value_msg) => {
                let entry = map_entry_name(fname);
                let value_type_name = value_msg.map(|m| format!(".gdamp.{m}"));
                d.nested_type.push(DescriptorProto {
                    name: Some(entry.clone()),
                    field: vec![
                        field("key", 1, Type::String, Label::Optional, None),
                        field("value", 2, value_ty, Label::Optional, value_type_name),
                    ],
                    options: Some(MessageOptions {
                        map_entry: Some(true),
                        ..Default::default()
                    }),
                    ..Default::default()
                });
                d.field.push(field(
                    fname,
                    number,
                    Type::Message,
                    Label::Repeated,
                    Some(format!(".gdamp.{name}.{entry}")),
                ));
            }
        }
    }
    d
}

/// The descriptor of `gdamp.proto`.
pub fn file_descriptor_set() -> FileDescriptorSet {
    FileDescriptorSet {
        file: vec![FileDescriptorProto {
            name: Some("gdamp.proto".to_string()),
            package: Some("gdamp".to_string()),
            message_type: MESSAGES.iter().map(|(n, f)| message(n, f)).collect(),
            syntax: Some("proto3".to_string()),
            ..Default::default()
        }],
    }
}

/// The encoded descriptor: the MCAP schema data of every gdamp channel.
pub fn file_descriptor_set_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| file_descriptor_set().encode_to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::*;
    use std::collections::BTreeMap;

    fn find<'a>(fds: &'a FileDescriptorSet, msg: &str) -> &'a DescriptorProto {
        fds.file[0]
            .message_type
            .iter()
            .find(|m| m.name() == msg)
            .unwrap_or_else(|| panic!("message {msg} missing from descriptor"))
    }

    fn type_word(f: &FieldDescriptorProto) -> &'static str {
        match f.r#type() {
            Type::Double => "double",
            Type::Float => "float",
            Type::Uint64 => "uint64",
            Type::Uint32 => "uint32",
            Type::Bool => "bool",
            Type::String => "string",
            Type::Bytes => "bytes",
            Type::Message => "message",
            other => panic!("unexpected type {other:?}"),
        }
    }

    /// Parses the messages of gdamp.proto: name -> [(field, number, declaration)], where the
    /// declaration is e.g. "repeated double" or "map<string, DoubleArray>".
    fn parse_proto(text: &str) -> BTreeMap<String, Vec<(String, i32, String)>> {
        let mut out = BTreeMap::new();
        let mut current: Option<String> = None;
        for line in text.lines() {
            let line = line.split("//").next().unwrap().trim();
            if line.is_empty() {
                continue;
            }
            if let Some(rest) = line.strip_prefix("message ") {
                let name = rest.trim_end_matches('{').trim().to_string();
                out.insert(name.clone(), Vec::new());
                current = Some(name);
            } else if line == "}" {
                current = None;
            } else if let Some(msg) = &current {
                let decl = line.strip_suffix(';').expect("field line ends with ;");
                let (lhs, number) = decl.split_once('=').expect("field has a number");
                let lhs = lhs.trim();
                let (ty, name) = lhs.rsplit_once(' ').unwrap();
                out.get_mut(msg).unwrap().push((
                    name.to_string(),
                    number.trim().parse().unwrap(),
                    ty.trim().to_string(),
                ));
            }
        }
        out
    }

    #[test]
    fn descriptor_matches_proto_text_field_by_field() {
        let fds =
            FileDescriptorSet::decode(file_descriptor_set_bytes()).expect("descriptor decodes");
        assert_eq!(fds.file.len(), 1);
        assert_eq!(fds.file[0].package(), "gdamp");
        assert_eq!(fds.file[0].syntax(), "proto3");
        let proto = parse_proto(PROTO_TEXT);
        let mut names: Vec<String> = fds.file[0]
            .message_type
            .iter()
            .map(|m| m.name().to_string())
            .collect();
        names.sort();
        assert_eq!(proto.keys().cloned().collect::<Vec<_>>(), names);
        for (msg, fields) in &proto {
            let d = find(&fds, msg);
            assert_eq!(d.field.len(), fields.len(), "field count of {msg}");
            for (name, number, decl) in fields {
                let f = d
                    .field
                    .iter()
                    .find(|f| f.name() == name)
                    .unwrap_or_else(|| panic!("{msg}.{name} missing from descriptor"));
                assert_eq!(f.number(), *number, "{msg}.{name} number");
                let expected = if let Some(map) = decl.strip_prefix("map<") {
                    let value = map.trim_end_matches('>').split(',').nth(1).unwrap().trim();
                    let entry = d
                        .nested_type
                        .iter()
                        .find(|n| format!(".gdamp.{msg}.{}", n.name()) == f.type_name())
                        .expect("map entry type");
                    assert!(entry.options.as_ref().unwrap().map_entry());
                    let v = &entry.field[1];
                    let vt = if v.r#type() == Type::Message {
                        v.type_name().trim_start_matches(".gdamp.").to_string()
                    } else {
                        type_word(v).to_string()
                    };
                    assert_eq!(type_word(&entry.field[0]), "string");
                    assert_eq!(f.label(), Label::Repeated);
                    format!("map<string, {vt}>") == format!("map<string, {value}>")
                } else {
                    let repeated = if f.label() == Label::Repeated {
                        "repeated "
                    } else {
                        ""
                    };
                    *decl == format!("{repeated}{}", type_word(f))
                };
                assert!(
                    expected,
                    "{msg}.{name}: proto says `{decl}`, descriptor differs"
                );
            }
        }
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
