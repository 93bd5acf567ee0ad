#!/usr/bin/env python3
"""Check a gdamp log with an independent reader: the official `mcap` and `mcap-protobuf-support`
packages (PyPI), which know nothing of gdamp but the protobuf schemas embedded in the log.

    python3 tests/conformance/check_log.py LOG INFO_JSON

INFO_JSON is the output of `gdamp info --json LOG` (our reader's view). Every channel is decoded
here; message counts, first and last log times, the metadata and a few field values must agree
with it. The Foxglove channels are checked as the 3D panel reads them: on /foxglove/scene the box
is one cube of the container's size (from the scene in the metadata) in frame `box`, the
granulate one sphere per particle, of its diameter, at its /particles position, in frame `world`;
/tf moves `box` in `world` with the drive (along its axis, by 2A). Exits 1 with one line per
mismatch, 2 on bad usage or an unreadable file.

Requires: pip install mcap mcap-protobuf-support
"""

import json
import math
import struct
import sys

try:
    from mcap.reader import make_reader
    from mcap.records import Channel, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    from mcap_protobuf.decoder import DecoderFactory
except ImportError as e:  # pragma: no cover
    sys.exit(f"check_log: {e}; install the readers with: pip install mcap mcap-protobuf-support")


class Checks:
    def __init__(self):
        self.passed = 0
        self.failures = []

    def eq(self, what, ours, theirs):
        """`ours`: from gdamp info; `theirs`: decoded here."""
        if ours == theirs or (
            isinstance(ours, float) and isinstance(theirs, float) and math.isnan(ours) and math.isnan(theirs)
        ):
            self.passed += 1
        else:
            self.failures.append(f"{what}: gdamp info says {ours!r}, the log holds {theirs!r}")

    def true(self, what, cond, detail=""):
        if cond:
            self.passed += 1
        else:
            self.failures.append(f"{what}{': ' + detail if detail else ''}")


def read_log(path, complete):
    """All decoded messages as (topic, schema name, log_time, message), and the metadata."""
    messages = []
    metadata = {}
    with open(path, "rb") as f:
        if complete:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            header = reader.get_header()
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                messages.append((channel.topic, schema.name, message.log_time, decoded))
            for m in reader.iter_metadata():
                metadata[m.name] = dict(m.metadata)
            return header, messages, metadata
        # No summary: read it as a stream of records, up to where it breaks off.
        header = None
        schemas, channels, decoders = {}, {}, {}
        factory = DecoderFactory()
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Header):
                    header = record
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    schema = schemas[channel.schema_id]
                    if record.channel_id not in decoders:
                        decoders[record.channel_id] = factory.decoder_for(channel.message_encoding, schema)
                    decoded = decoders[record.channel_id](record.data)
                    messages.append((channel.topic, schema.name, record.log_time, decoded))
        except Exception as e:  # a truncated log ends with an error after its last chunk
            print(f"check_log: the log breaks off: {type(e).__name__}: {e} (expected for an incomplete log)")
    return header, messages, metadata


def scene_of(metadata):
    """The run's scene (a dict) from the `gdamp` metadata record, or None."""
    text = metadata.get("gdamp", {}).get("scene")
    if text is None:
        return None
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        try:
            import tomli as tomllib
        except ImportError:
            print("check_log: no tomllib (Python < 3.11) and no tomli: scene-based checks skipped")
            return None
    return tomllib.loads(text)


def scene_value(scene, path):
    """scene[path[0]][path[1]]..., or None where the scene lacks it."""
    for k in path:
        if not isinstance(scene, dict) or k not in scene:
            return None
        scene = scene[k]
    return scene


def stamp_ns(ts):
    return ts.seconds * 1_000_000_000 + ts.nanos


def check_foxglove(c, frames, scenes, tfs, scene, cavities=None, meshes=None):
    """What Foxglove's 3D panel needs to show a moving damper: per frame a SceneUpdate with the box
    (a cube per cavity, of its size at its centre, as the metadata's `cavities` lists them, or one
    of the container's size, locked to frame `box`) and the granulate (one sphere per
    particle at its position, of its diameter, in frame `world`), and a `world` -> `box`
    FrameTransform that moves the box with the drive."""
    frame_at = {t: p for t, p in frames}
    key = lambda *path: scene_value(scene, path)
    size, radius = key("container", "size"), key("particles", "radius")
    drive = [key("drive", k) for k in ("axis", "amplitude", "frequency")]
    if None in (size, radius, *drive):
        print("check_log: the scene in the metadata lacks container.size, particles.radius or drive.{axis,amplitude,frequency}: checks against it skipped")
    identity = lambda q: (q.x, q.y, q.z, q.w) == (0, 0, 0, 1)
    problems = []
    for t, s in scenes:
        frame = frame_at.get(t)
        if frame is None:
            problems.append(f"scene at {t} ns has no /particles frame at that time")
            break
        ids = sorted(e.id for e in s.entities)
        if ids != ["box", "granulate"] or s.deletions:
            problems.append(f"at {t} ns: entities {ids}, {len(s.deletions)} deletions")
            break
        box = next(e for e in s.entities if e.id == "box")
        grains = next(e for e in s.entities if e.id == "granulate")
        if any(stamp_ns(e.timestamp) != t for e in s.entities):
            problems.append(f"at {t} ns: entity timestamps {[stamp_ns(e.timestamp) for e in s.entities]}")
            break
        if (box.frame_id, box.frame_locked, grains.frame_id) != ("box", True, "world"):
            problems.append(f"at {t} ns: box in '{box.frame_id}' (locked {box.frame_locked}), granulate in '{grains.frame_id}'")
            break
        expected = [(list(k["centre"]), list(k["size"])) for k in cavities] if cavities else [([0.0, 0.0, 0.0], size)]
        if meshes:
            # mesh walls: one triangle list of every mesh's triangles; a cube only for a box beside them
            want = sum(m["triangles"] for m in meshes)
            got = sum(len(tl.points) for tl in box.triangles)
            if len(box.triangles) != 1 or got != 3 * want:
                problems.append(f"at {t} ns: mesh walls drawn as {len(box.triangles)} triangle lists of {got} points; the meshes have {want} triangles")
                break
            if any(m["key"] == "container.mesh" for m in meshes):
                expected = []
        if len(box.cubes) != len(expected) or box.spheres or grains.cubes or grains.lines:
            problems.append(f"at {t} ns: box has {len(box.cubes)} cubes for {len(expected)} cavities and {len(box.spheres)} spheres")
            break
        points = [(q.x, q.y, q.z) for line in box.lines for q in line.points]
        if len(points) != 24 * len(expected):
            problems.append(f"at {t} ns: box edges: {len(points)} points for {len(expected)} boxes")
            break
        for k, (cube, (centre, want)) in enumerate(zip(box.cubes, expected)):
            cube_size = [cube.size.x, cube.size.y, cube.size.z]
            p = [cube.pose.position.x, cube.pose.position.y, cube.pose.position.z]
            if p != centre or not identity(cube.pose.orientation) or not 0 < cube.color.a < 1:
                problems.append(f"at {t} ns: cube {k} pose {p} (cavity centre {centre}) or colour {cube.color} (translucent)")
                break
            if want is not None and cube_size != want:
                problems.append(f"at {t} ns: box cube {k} {cube_size}, cavity size {want}")
                break
            half = [x / 2 for x in cube_size]
            mine = points[24 * k:24 * k + 24]
            corners = all(abs(abs(v - c0) - h) < 1e-12 * max(half) for q in mine for v, c0, h in zip(q, centre, half))
            if len(set(mine)) != 8 or not corners:
                problems.append(f"at {t} ns: box {k} edges: {len(set(mine))} corners")
                break
        if problems:
            break
        if len(grains.spheres) != frame.count:
            problems.append(f"at {t} ns: {len(grains.spheres)} spheres for {frame.count} particles")
            break
        d = 2 * (radius if radius is not None else frame.radius)
        bad = [k for k, g in enumerate(grains.spheres)
               if not all(math.isclose(x, d, rel_tol=1e-6) for x in (g.size.x, g.size.y, g.size.z))]
        if bad:
            g = grains.spheres[bad[0]].size
            problems.append(f"at {t} ns: sphere {bad[0]} is {g.x} x {g.y} x {g.z}, particle diameter {d}")
            break
        bad = [k for k, g in enumerate(grains.spheres)
               if (g.pose.position.x, g.pose.position.y, g.pose.position.z) != tuple(frame.positions[3 * k:3 * k + 3])
               or not identity(g.pose.orientation)]
        if bad:
            problems.append(f"at {t} ns: sphere {bad[0]} is not at particle {bad[0]}'s position")
            break
    c.true("/foxglove/scene: box cube of the container size in frame box, one sphere of the particle diameter per particle, at its position", not problems, "; ".join(problems))
    c.true("/foxglove/scene present for the frames", bool(scenes) or not frames, "no scene messages")

    problems = []
    for t, tf in tfs:
        if (tf.parent_frame_id, tf.child_frame_id) != ("world", "box"):
            problems.append(f"at {t} ns: {tf.parent_frame_id} -> {tf.child_frame_id}")
            break
        frame = frame_at.get(t)
        tr = [tf.translation.x, tf.translation.y, tf.translation.z]
        if stamp_ns(tf.timestamp) != t or not identity(tf.rotation) or frame is None or tr != list(frame.box_centre):
            problems.append(f"at {t} ns: stamp {stamp_ns(tf.timestamp)}, translation {tr}, frame box centre {frame and list(frame.box_centre)}")
            break
    c.true("/tf: world -> box at the box centre of every frame", not problems, "; ".join(problems))
    if None not in drive and len(tfs) > 1:
        # The box moves along the drive axis only, by x(t) = A sin(w t): over a whole period of
        # frames the sampled travel is 2A (to within the sampling).
        axis_name, a, frequency = drive
        axis = "xyz".index(axis_name)
        along = [[tf.translation.x, tf.translation.y, tf.translation.z][axis] for _, tf in tfs]
        across = {tuple(v for i, v in enumerate([tf.translation.x, tf.translation.y, tf.translation.z]) if i != axis) for _, tf in tfs}
        span_s = (tfs[-1][0] - tfs[0][0]) * 1e-9
        travel = max(along) - min(along)
        full = span_s * frequency >= 1
        c.true("/tf: the box moves along the drive axis only, by 2A over a period",
               len(across) == 1 and travel <= 2 * a * (1 + 1e-9) and (not full or travel >= 2 * a * 0.99),
               f"travel {travel} m along {axis_name} (2A = {2 * a} m), {len(across)} positions across")


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    log_path, info_path = argv[1], argv[2]
    with open(info_path) as f:
        info = json.load(f)
    try:
        header, messages, metadata = read_log(log_path, info["complete"])
    except Exception as e:
        print(f"check_log: the official reader cannot read {log_path}: {type(e).__name__}: {e}", file=sys.stderr)
        return 2

    c = Checks()
    c.eq("MCAP profile", "gdamp", header.profile)
    c.eq("total message count", info["message_count"], len(messages))
    by_topic = {}
    for topic, schema, t, m in messages:
        by_topic.setdefault(topic, []).append((schema, t, m))
    c.eq("topics", sorted(ch["topic"] for ch in info["channels"] if ch["message_count"] > 0), sorted(by_topic))
    for ch in info["channels"]:
        got = by_topic.get(ch["topic"], [])
        c.eq(f"{ch['topic']}: message count", ch["message_count"], len(got))
        if not got:
            continue
        times = [t for _, t, _ in got]
        c.eq(f"{ch['topic']}: first log time (ns)", ch["first_ns"], min(times))
        c.eq(f"{ch['topic']}: last log time (ns)", ch["last_ns"], max(times))
        c.eq(f"{ch['topic']}: schema", ch["schema"], got[0][0])
        c.true(f"{ch['topic']}: log times in order", times == sorted(times))
    if messages:
        all_times = [t for _, _, t, _ in messages]
        c.eq("first log time (ns)", info["start_ns"], min(all_times))
        c.eq("last log time (ns)", info["end_ns"], max(all_times))
    c.eq("metadata", info["metadata"], metadata)

    def msgs(topic):
        return [(t, m) for _, t, m in by_topic.get(topic, [])]

    last = info["last"]
    # walls by id, as the metadata lists them (logs from before wall ids: the box's six faces)
    walls_text = metadata.get("gdamp", {}).get("walls")
    walls = len(json.loads(walls_text)) if walls_text is not None else 6
    c.true("metadata walls: at least one", walls > 0)
    # /wall: vector sizes, time = log time, last values.
    wall = msgs("/wall")
    for t, w in wall:
        if len(w.force) != 3 or len(w.wall_force) != 3 * walls or len(w.impulse) != 3:
            c.true("/wall vector sizes", False, f"at {t} ns: force {len(w.force)}, wall_force {len(w.wall_force)} for {walls} walls, impulse {len(w.impulse)}")
            break
        if round(w.time * 1e9) != t:
            c.true("/wall time = log time", False, f"time {w.time} s at log time {t} ns")
            break
    else:
        c.true("/wall vector sizes and times", True)
    if wall and last["wall"]:
        w = wall[-1][1]
        c.eq("last /wall step", last["wall"]["step"], w.step)
        c.eq("last /wall work", last["wall"]["work"], w.work)

    # /energy: last values, and the walls' work agrees between /wall and /energy at a shared step.
    energy = msgs("/energy")
    if energy and last["energy"]:
        e = energy[-1][1]
        c.eq("last /energy step", last["energy"]["step"], e.step)
        c.eq("last /energy wall_work", last["energy"]["wall_work"], e.wall_work)
        wall_by_step = {w.step: w.work for _, w in wall}
        shared = [e for _, e in energy if e.step in wall_by_step]
        if shared:
            e = shared[-1]
            c.eq(f"/wall work vs /energy wall_work at step {e.step}", wall_by_step[e.step], e.wall_work)

    # /particles: count matches the arrays and gdamp info; the scene shows the same particles.
    frames = msgs("/particles")
    for t, p in frames:
        n = p.count
        if not (len(p.positions) == len(p.velocities) == len(p.angular_velocities) == 3 * n and len(p.box_centre) == 3):
            c.true("/particles array sizes", False, f"at {t} ns: count {n}, positions {len(p.positions)}")
            break
    else:
        c.true("/particles array sizes", True)
    if frames and last["frame"]:
        p = frames[-1][1]
        c.eq("particle count", last["frame"]["count"], p.count)
        # float32 in the log; the JSON prints its shortest decimal form.
        as_f32 = lambda x: struct.unpack("f", struct.pack("f", x))[0]
        c.eq("particle radius (float32)", as_f32(last["frame"]["radius"]), as_f32(p.radius))
    cavities_text = metadata.get("gdamp", {}).get("cavities")
    cavities = json.loads(cavities_text) if cavities_text is not None else None
    meshes_text = metadata.get("gdamp", {}).get("meshes")
    meshes = json.loads(meshes_text) if meshes_text is not None else None
    check_foxglove(c, frames, msgs("/foxglove/scene"), msgs("/tf"), scene_of(metadata), cavities, meshes)

    # /period and /snapshot.
    periods = msgs("/period")
    if periods and last["period"]:
        p = periods[-1][1]
        c.eq("last /period index", last["period"]["index"], p.index)
        c.eq("last /period efficiency", last["period"]["efficiency"], p.efficiency)
        c.true("/period indices count up", [q.index for _, q in periods] == list(range(periods[0][1].index, periods[0][1].index + len(periods))))
    snaps = msgs("/snapshot")
    if snaps and last["snapshot"]:
        s = snaps[-1][1]
        c.eq("last /snapshot step", last["snapshot"]["step"], s.step)
        bad = [k for k, a in s.arrays.items() if a.width == 0 or len(a.values) % a.width]
        c.true("/snapshot tables have whole rows", not bad, f"tables {bad}")

    print(f"check_log: {log_path}: {len(messages)} messages on {len(by_topic)} channels decoded by the official reader")
    for f in c.failures:
        print(f"MISMATCH {f}")
    print(f"check_log: {c.passed} passed, {len(c.failures)} failed")
    return 1 if c.failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
