"""One MCAP log per episode, for Foxglove: plottable JSON topics and 3D frame transforms.

Topics (JSON messages with JSON-schema channels, zstd chunks, log_time = simulation time):

    /wrench/true        {fx, fy, tz}                     N, N·m, heading frame at the grasp
    /wrench/estimated   {fx, fy, tz}                     when an estimator ran
    /arm/joints         {position[6], velocity[6], command[6]}  rad, rad/s
    /legs/joints        {position[12], velocity[12], command[12]} (the legs embodiment)
    /base/command       {vx, vy, wz}                     m/s, rad/s, heading frame
    /base/twist         {vx, vy, wz}                     m/s, rad/s, heading frame
    /ee/wrench          {force{x,y,z}, torque{x,y,z}}    N, N·m, world
    /reward             {total, <term>...}
    /wrench/leader      {fx, fy, tz}                     teams: the leader's intent, world
    /tf                 foxglove.FrameTransform for world -> base, ee, payload

A team episode (R > 1) has every per-robot topic once per robot, under ``/r{k}`` (for
example ``/r1/wrench/true``: the wrench robot 1 received), and frames ``r{k}/base`` and
``r{k}/ee``.
"""

from __future__ import annotations

import json
import struct
import zlib

import numpy as np

from paint_data.datasets.schema import (
    FPS,
    LEADER_WRENCH_KEY,
    reward_term_names,
    robot_columns,
)
from paint_data.sim.rewards import REWARD_TERMS

__all__ = ["encode_episode_mcap", "write_mcap", "TOPICS"]

_NUMBER = {"type": "number"}


def _object(*names):
    return {"type": "object", "properties": {n: _NUMBER for n in names}}


_VECTOR3 = _object("x", "y", "z")
_ARRAY = {"type": "array", "items": _NUMBER}
FRAME_TRANSFORM_SCHEMA = {
    "title": "foxglove.FrameTransform",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"},
                                                        "nsec": {"type": "integer"}}},
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": _VECTOR3,
        "rotation": _object("x", "y", "z", "w"),
    },
}
TOPICS = {
    "/wrench/true": ("paint.Wrench2D", _object("fx", "fy", "tz")),
    "/wrench/estimated": ("paint.Wrench2D", _object("fx", "fy", "tz")),
    "/arm/joints": ("paint.ArmJoints", {"type": "object", "properties": {
        "position": _ARRAY, "velocity": _ARRAY, "command": _ARRAY}}),
    "/legs/joints": ("paint.LegJoints", {"type": "object", "properties": {
        "position": _ARRAY, "velocity": _ARRAY, "command": _ARRAY}}),
    "/base/command": ("paint.Twist2D", _object("vx", "vy", "wz")),
    "/base/twist": ("paint.Twist2D", _object("vx", "vy", "wz")),
    "/ee/wrench": ("paint.Wrench", {"type": "object", "properties": {
        "force": _VECTOR3, "torque": _VECTOR3}}),
    "/reward": ("paint.Reward", _object("total", *REWARD_TERMS)),
    "/wrench/leader": ("paint.Wrench2D", _object("fx", "fy", "tz")),
    "/tf": ("foxglove.FrameTransform", FRAME_TRANSFORM_SCHEMA),
}


def _rows(fmt: str, *columns: np.ndarray) -> list[bytes]:
    """One JSON message per row from a printf template, formatted for all rows in one call."""
    table = np.concatenate([np.asarray(c, dtype=np.float64).reshape(len(c), -1)
                            for c in columns], axis=1)
    text = "\n".join([fmt] * len(table)) % tuple(table.ravel().tolist())
    return text.encode().split(b"\n")


def _tf_rows(name: str, pose: np.ndarray, times_ns: np.ndarray) -> list[bytes]:
    head = '{"timestamp":{"sec":%d,"nsec":%d},"parent_frame_id":"world","child_frame_id":"'
    fmt = head + name + '","translation":{"x":%.6g,"y":%.6g,"z":%.6g},' \
                        '"rotation":{"x":%.6g,"y":%.6g,"z":%.6g,"w":%.6g}}'
    sec, nsec = np.divmod(times_ns, 1_000_000_000)
    values = np.concatenate([sec[:, None], nsec[:, None], pose[:, [0, 1, 2, 4, 5, 6, 3]]], 1)
    text = "\n".join([fmt] * len(values)) % tuple(values.ravel().tolist())
    return text.encode().split(b"\n")


def _robot_messages(frames: dict[str, np.ndarray], robot: int, robots: int,
                    prefix: str) -> dict[str, list[bytes]]:
    def column(key):
        value = np.asarray(frames[key])
        value = value.reshape(len(value), -1)
        return value[:, robot_columns(key, value.shape[1], robot, robots)]

    state = column("observation.state")
    terms = column("next.reward_terms")
    term_names = reward_term_names(terms.shape[1])
    joints = state.shape[1] // 3  # o_trans frame: positions, velocities, commands
    messages = {
        f"{prefix}/wrench/true": _rows('{"fx":%.6g,"fy":%.6g,"tz":%.6g}',
                                       column("observation.privileged.wrench")),
        f"{prefix}/{'arm' if joints == 6 else 'legs'}/joints": _rows(
            '{"position":[%s],"velocity":[%s],"command":[%s]}'.replace(
                "%s", ",".join(["%.6g"] * joints)), state),
        f"{prefix}/base/command": _rows('{"vx":%.6g,"vy":%.6g,"wz":%.6g}',
                                        column("action")[:, :3]),
        f"{prefix}/base/twist": _rows('{"vx":%.6g,"vy":%.6g,"wz":%.6g}',
                                      column("observation.base.twist")),
        f"{prefix}/ee/wrench": _rows('{"force":{"x":%.6g,"y":%.6g,"z":%.6g},'
                                     '"torque":{"x":%.6g,"y":%.6g,"z":%.6g}}',
                                     column("observation.ee.wrench")),
        f"{prefix}/reward": _rows(
            "{" + ",".join(f'"{k}":%.6g' for k in ("total", *term_names)) + "}",
            column("next.reward"), terms),
    }
    if "observation.estimated.wrench" in frames:
        messages[f"{prefix}/wrench/estimated"] = _rows('{"fx":%.6g,"fy":%.6g,"tz":%.6g}',
                                                       column("observation.estimated.wrench"))
    return messages


def encode_episode_mcap(frames: dict[str, np.ndarray], episode_meta: dict,
                        robots: int = 1) -> bytes:
    """Encode one episode's frames (the dataset's features; a team's with ``robots`` > 1)
    as MCAP bytes."""
    n = len(frames["observation.state"])
    times = np.arange(n, dtype=np.int64) * (1_000_000_000 // FPS)
    messages: dict[str, list[bytes]] = {}
    poses = []
    for k in range(robots):
        prefix, frame = ("", "") if robots == 1 else (f"/r{k}", f"r{k}/")
        messages.update(_robot_messages(frames, k, robots, prefix))
        for name, key in (("base", "observation.base.pose"), ("ee", "observation.ee.pose")):
            value = np.asarray(frames[key])
            poses.append((frame + name, value[:, robot_columns(key, value.shape[1], k, robots)]))
    if robots > 1 and LEADER_WRENCH_KEY in frames:
        messages["/wrench/leader"] = _rows('{"fx":%.6g,"fy":%.6g,"tz":%.6g}',
                                           frames[LEADER_WRENCH_KEY])
    poses.append(("payload", frames["observation.payload.pose"]))
    tf = [_tf_rows(name, pose, times) for name, pose in poses]

    channel_topics = list(messages) + ["/tf"]
    per_frame = [messages[t] for t in messages] + tf
    channel_of_stream = list(range(len(messages))) + [len(messages)] * len(tf)
    return write_mcap(channel_topics, per_frame, channel_of_stream, times.tolist(),
                      {"episode": {k: str(v) for k, v in episode_meta.items()}})


# ------------------------------------------------------------------ MCAP container
# The mcap package's Python Writer spends ~14 µs per message in record serialisation, which
# alone would halve collection throughput (9 messages per 50 Hz frame). This encoder writes the
# same format (MCAP v0: chunked, zstd, message and chunk indexes, statistics, summary), with
# one struct.pack per message; tests read every file back with the mcap package's reader.
MAGIC = b"\x89MCAP0\r\n"
_MESSAGE_HEADER = np.dtype([("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"),
                            ("sequence", "<u4"), ("log_time", "<u8"),
                            ("publish_time", "<u8")])  # packed: 31 bytes
CHUNK_BYTES = 1 << 20


def _string(text: str) -> bytes:
    data = text.encode()
    return struct.pack("<I", len(data)) + data


def _record(opcode: int, content: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(content)) + content


def _map(pairs: bytes) -> bytes:
    return struct.pack("<I", len(pairs)) + pairs


def write_mcap(topics: list[str], streams: list[list[bytes]], stream_channel: list[int],
               times_ns: list[int], metadata: dict[str, dict[str, str]]) -> bytes:
    """MCAP bytes: channel ``stream_channel[k]`` (topic ``topics[c]``, JSON with the
    schema in ``TOPICS``) gets message ``streams[k][i]`` at ``times_ns[i]``."""
    import zstandard

    out = bytearray(MAGIC)
    out += _record(0x01, _string("") + _string("paint-data"))
    schema_ids: dict[str, int] = {}
    schema_records, channel_records = [], []
    for channel_id, topic in enumerate(topics):
        name, schema = TOPICS[topic if topic in TOPICS else "/" + topic.split("/", 2)[2]]
        if name not in schema_ids:
            schema_ids[name] = len(schema_ids) + 1
            data = json.dumps(schema).encode()
            schema_records.append(_record(0x03, struct.pack("<H", schema_ids[name])
                                          + _string(name) + _string("jsonschema")
                                          + struct.pack("<I", len(data)) + data))
        channel_records.append(_record(0x04, struct.pack("<HH", channel_id, schema_ids[name])
                                       + _string(topic) + _string("json") + _map(b"")))
    for record in schema_records + channel_records:
        out += record

    compressor = zstandard.ZstdCompressor(level=1)
    n_frames, n_streams = len(times_ns), len(streams)
    channel = np.asarray(stream_channel, dtype=np.uint16)
    sizes = np.array([[len(m) for m in stream] for stream in streams], dtype=np.int64).T
    header = np.zeros((n_frames, n_streams), dtype=_MESSAGE_HEADER)  # frame-major order
    header["opcode"] = 0x05
    header["length"] = 22 + sizes
    header["channel"] = channel[None, :]
    header["sequence"] = np.arange(n_frames, dtype=np.uint32)[:, None]
    header["log_time"] = np.asarray(times_ns, dtype=np.uint64)[:, None]
    header["publish_time"] = header["log_time"]
    raw = header.tobytes()
    record_sizes = (31 + sizes).ravel()
    frame_bytes = (31 + sizes).sum(axis=1)
    chunk_indexes, counts = [], np.bincount(np.repeat(channel[None], n_frames, 0).ravel(),
                                            minlength=len(topics))
    first = 0
    while first < n_frames:
        last = int(np.searchsorted(np.cumsum(frame_bytes[first:]), CHUNK_BYTES)) + first + 1
        last = min(max(last, first + 1), n_frames)
        begin, stop = first * n_streams * 31, last * n_streams * 31
        pieces = [None] * (2 * (last - first) * n_streams)
        pieces[0::2] = [raw[j:j + 31] for j in range(begin, stop, 31)]
        pieces[1::2] = [m for row in zip(*(stream[first:last] for stream in streams))
                        for m in row]
        body = b"".join(pieces)
        sizes_here = record_sizes[first * n_streams:last * n_streams]
        offsets = np.concatenate([[0], np.cumsum(sizes_here)[:-1]]).reshape(-1, n_streams)
        t_here = np.asarray(times_ns[first:last], dtype=np.uint64)
        start, end = int(t_here[0]), int(t_here[-1])
        compressed = compressor.compress(body)
        chunk_offset = len(out)
        out += _record(0x06, struct.pack("<QQQI", start, end, len(body), zlib.crc32(body))
                       + _string("zstd") + struct.pack("<Q", len(compressed)) + compressed)
        chunk_length = len(out) - chunk_offset
        index_offsets, index_start = [], len(out)
        for c in range(len(topics)):
            columns = np.flatnonzero(channel == c)
            if columns.size == 0:
                continue
            entries = np.empty((last - first, columns.size, 2), dtype=np.uint64)
            entries[:, :, 0] = t_here[:, None]
            entries[:, :, 1] = offsets[:, columns]
            index_offsets.append((c, len(out)))
            out += _record(0x07, struct.pack("<H", c) + _map(entries.reshape(-1, 2).tobytes()))
        pairs = b"".join(struct.pack("<HQ", c, o) for c, o in index_offsets)
        chunk_indexes.append(_record(0x08, struct.pack("<QQQQ", start, end, chunk_offset,
                                                       chunk_length) + _map(pairs)
                                     + struct.pack("<Q", len(out) - index_start)
                                     + _string("zstd")
                                     + struct.pack("<QQ", len(compressed), len(body))))
        first = last
    counts = counts.tolist()
    metadata_indexes = []
    for name, values in metadata.items():
        offset = len(out)
        pairs = b"".join(_string(k) + _string(v) for k, v in values.items())
        out += _record(0x0C, _string(name) + _map(pairs))
        metadata_indexes.append(_record(0x0D, struct.pack("<QQ", offset, len(out) - offset)
                                        + _string(name)))
    out += _record(0x0F, struct.pack("<I", 0))

    summary_start = len(out)
    channel_counts = b"".join(struct.pack("<HQ", c, k) for c, k in enumerate(counts))
    statistics = _record(0x0B, struct.pack(
        "<QHIIIIQQ", sum(counts), len(schema_records), len(channel_records), 0,
        len(metadata_indexes), len(chunk_indexes), times_ns[0] if times_ns else 0,
        times_ns[-1] if times_ns else 0) + _map(channel_counts))
    groups = [(0x03, schema_records), (0x04, channel_records), (0x0B, [statistics]),
              (0x08, chunk_indexes), (0x0D, metadata_indexes)]
    group_spans = []
    for opcode, records in groups:
        if records:
            begin = len(out)
            for record in records:
                out += record
            group_spans.append((opcode, begin, len(out) - begin))
    summary_offset_start = len(out)
    for opcode, begin, length in group_spans:
        out += _record(0x0E, struct.pack("<BQQ", opcode, begin, length))
    footer_head = struct.pack("<BQ", 0x02, 20) + struct.pack("<QQ", summary_start,
                                                              summary_offset_start)
    crc = zlib.crc32(bytes(out[summary_start:]) + footer_head)
    out += footer_head + struct.pack("<I", crc) + MAGIC
    return bytes(out)
