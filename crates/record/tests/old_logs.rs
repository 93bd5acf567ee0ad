//! Logs written before the schema was generated from `proto/gdamp.proto` (when the descriptor
//! and the structs were kept by hand) read exactly with the generated ones.
//!
//! `fixtures/logs/before-generated-schema.mcap` was written at a33b63a by
//! `gdamp run fixtures/scenes/small-fast.toml --periods 2 -o fixtures/logs/before-generated-schema.mcap`
//! and is never regenerated: it is the old format's witness.

use std::collections::BTreeMap;
use std::path::PathBuf;

use gdamp_record::schema::{file_descriptor_set, SCHEMA_ENCODING};
use gdamp_record::{topic, GdampMessage, LogReader};
use prost::Message as _;
use prost_types::{DescriptorProto, FileDescriptorSet};

fn old_log() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/logs/before-generated-schema.mcap")
}

/// One field: (name, number, type, label, type name).
type Field = (String, i32, i32, i32, String);
/// Every message's fields by the message's full name.
type Messages = BTreeMap<String, Vec<Field>>;

/// A message's fields, in number order.
fn fields(d: &DescriptorProto) -> Vec<Field> {
    let mut f: Vec<_> = d
        .field
        .iter()
        .map(|f| {
            (
                f.name().to_string(),
                f.number(),
                f.r#type() as i32,
                f.label() as i32,
                f.type_name().to_string(),
            )
        })
        .collect();
    f.sort_by_key(|x| x.1);
    f
}

/// Every message of the set, nested map entries included, by full name.
fn messages(fds: &FileDescriptorSet) -> Messages {
    fn walk(prefix: &str, d: &DescriptorProto, out: &mut Messages) {
        let name = format!("{prefix}.{}", d.name());
        for n in &d.nested_type {
            walk(&name, n, out);
        }
        out.insert(name, fields(d));
    }
    let mut out = BTreeMap::new();
    for file in &fds.file {
        for d in &file.message_type {
            walk(file.package(), d, &mut out);
        }
    }
    out
}

#[test]
fn old_logs_embedded_schema_describes_the_generated_messages() {
    let bytes = std::fs::read(old_log()).expect("the old-format fixture log");
    let generated = messages(&file_descriptor_set());
    let mut checked = 0;
    let mut seen = std::collections::BTreeSet::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        if !schema.name.starts_with("gdamp.") || !seen.insert(schema.name.clone()) {
            continue;
        }
        assert_eq!(schema.encoding, SCHEMA_ENCODING);
        let old = messages(&FileDescriptorSet::decode(&schema.data[..]).unwrap());
        assert_eq!(old, generated, "schema {} of the old log", schema.name);
        checked += 1;
    }
    assert_eq!(checked, 5, "the five gdamp schemas: {seen:?}");
}

/// Decoding with the generated structs and encoding again gives back the bytes the old writer
/// stored, message by message: nothing is lost or read into the wrong field.
#[test]
fn old_logs_messages_decode_and_reencode_to_the_same_bytes() {
    fn same<T: GdampMessage>(raw: &[u8]) {
        let m = T::decode(raw).unwrap_or_else(|e| panic!("{}: {e}", T::SCHEMA_NAME));
        assert_eq!(
            m.encode_to_vec(),
            raw,
            "{} re-encodes differently",
            T::SCHEMA_NAME
        );
    }
    let bytes = std::fs::read(old_log()).unwrap();
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let raw = &m.data[..];
        match m.channel.topic.as_str() {
            topic::WALL => same::<gdamp_record::WallSample>(raw),
            topic::PARTICLES => same::<gdamp_record::ParticleFrame>(raw),
            topic::ENERGY => same::<gdamp_record::EnergySample>(raw),
            topic::PERIOD => same::<gdamp_record::PeriodSummary>(raw),
            topic::SNAPSHOT => same::<gdamp_record::Snapshot>(raw),
            _ => continue,
        }
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
    }
    // The reader agrees: every message of the old log reads through the typed API.
    let log = LogReader::open(old_log()).unwrap();
    assert!(log.is_complete());
    for (topic, n) in &counts {
        assert_eq!(log.message_count(topic), *n, "{topic}");
    }
    assert_eq!(
        log.wall(..).filter(|r| r.is_ok()).count() as u64,
        counts[topic::WALL]
    );
    assert_eq!(log.periods().filter(|r| r.is_ok()).count(), 2);
    assert_eq!(counts.len(), 5, "{counts:?}");
}
