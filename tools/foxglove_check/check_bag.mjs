#!/usr/bin/env node
// Decode a recorded MCAP bag with Foxglove's own TypeScript stack and check its frame tree.
//
//   node check_bag.mjs BAG.mcap [--root FRAME] [--frames F1,F2,...]
//
// Reads the bag as Foxglove Studio does: @mcap/core's indexed reader (summary, chunk indexes,
// CRCs checked) with @mcap/support's decompressors (zstd, lz4), each channel's ros2msg schema
// parsed by @foxglove/rosmsg (ros2: true) and its CDR messages decoded by
// @foxglove/rosmsg2-serialization's MessageReader. Checks:
//   - every message of every topic decodes, with no bytes left over past the last field other
//     than alignment padding (< 8 bytes), and the count per channel equals the bag's statistics;
//   - the tf tree (every tf2_msgs/msg/TFMessage channel, /tf and /tf_static): each child frame has
//     one parent, the tree has one root (--root, if given), no cycle, and holds every --frames
//     frame; every frame_id of every visualization_msgs/msg/MarkerArray marker is in the tree.
// Prints one JSON object on stdout (topics, frames, problems); exit 0 if there is no problem,
// 1 if there is one, 2 on a bad command line or an unreadable file.
import { readFile } from "node:fs/promises";

import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

const TF_TYPE = "tf2_msgs/msg/TFMessage";
const MARKERS_TYPE = "visualization_msgs/msg/MarkerArray";
const MAX_PADDING_BYTES = 7;

function usage(message) {
  process.stderr.write(`check_bag: error: ${message} (usage: check_bag.mjs BAG.mcap [--root FRAME] [--frames F1,F2,...])\n`);
  process.exit(2);
}

function parseArgs(argv) {
  const args = { bag: undefined, root: undefined, frames: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--root" || a === "--frames") {
      const value = argv[++i];
      if (value === undefined || value === "") usage(`${a} needs a value`);
      if (a === "--root") args.root = value;
      else args.frames = value.split(",").filter((f) => f.length > 0);
    } else if (a.startsWith("--")) {
      usage(`unknown option ${a}`);
    } else if (args.bag === undefined) {
      args.bag = a;
    } else {
      usage(`unexpected argument ${a}`);
    }
  }
  if (args.bag === undefined) usage("no bag given");
  return args;
}

function bufferReadable(bytes) {
  return {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, size) => {
      const start = Number(offset);
      const end = start + Number(size);
      if (end > bytes.byteLength) throw new Error(`read past the end of the file (${end} > ${bytes.byteLength})`);
      return bytes.subarray(start, end);
    },
  };
}

/** The frame tree of the TFMessage messages: child -> set of parents. */
function addTransforms(tree, message) {
  for (const t of message.transforms ?? []) {
    const child = t.child_frame_id;
    const parent = t.header.frame_id;
    if (!tree.has(child)) tree.set(child, new Set());
    tree.get(child).add(parent);
  }
}

function checkTree(tree, root, required, markerFrames) {
  const problems = [];
  const parentOf = new Map();
  for (const [child, parents] of tree) {
    if (parents.size !== 1) problems.push(`frame ${child} has ${parents.size} parents: ${[...parents].join(", ")}`);
    parentOf.set(child, [...parents][0]);
  }
  const frames = new Set([...parentOf.keys(), ...parentOf.values()]);
  const roots = [...frames].filter((f) => !parentOf.has(f));
  if (roots.length !== 1) problems.push(`the tf tree has ${roots.length} roots: ${roots.join(", ") || "none"}`);
  if (root !== undefined && !(roots.length === 1 && roots[0] === root)) {
    problems.push(`the tf tree's root is not ${root} (roots: ${roots.join(", ") || "none"})`);
  }
  for (const f of frames) {
    const seen = new Set([f]);
    let at = f;
    while (parentOf.has(at)) {
      at = parentOf.get(at);
      if (seen.has(at)) { problems.push(`frame ${f} is in a cycle`); break; }
      seen.add(at);
    }
  }
  for (const f of required) if (!frames.has(f)) problems.push(`frame ${f} is not in the tf tree`);
  for (const f of markerFrames) if (!frames.has(f)) problems.push(`a marker's frame ${f} is not in the tf tree`);
  return { problems, parentOf: Object.fromEntries([...parentOf].sort()), roots };
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  let bytes;
  try {
    bytes = await readFile(args.bag);
  } catch (error) {
    process.stderr.write(`check_bag: error: ${args.bag}: ${error.message}\n`);
    process.exit(2);
  }
  const reader = await McapIndexedReader.Initialize({
    readable: bufferReadable(bytes),
    decompressHandlers: await loadDecompressHandlers(),
  });
  const problems = [];
  const decoders = new Map();
  const topics = {};
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    const info = { type: schema?.name, messages: 0, decoded: 0, expected: 0 };
    topics[channel.topic] = info;
    if (schema === undefined || schema.encoding !== "ros2msg" || channel.messageEncoding !== "cdr") {
      problems.push(`${channel.topic}: schema encoding ${schema?.encoding} / message encoding ${channel.messageEncoding}, not ros2msg / cdr`);
      continue;
    }
    try {
      const definitions = parse(new TextDecoder().decode(schema.data), { ros2: true });
      decoders.set(channel.id, { reader: new MessageReader(definitions), type: schema.name });
    } catch (error) {
      problems.push(`${channel.topic}: the ${schema.name} schema does not parse: ${error.message}`);
    }
    info.expected = Number(reader.statistics?.channelMessageCounts.get(channel.id) ?? 0n);
  }
  const tree = new Map();
  const markerFrames = new Set();
  let markers = 0;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(message.channelId);
    const info = topics[channel.topic];
    info.messages += 1;
    const decoder = decoders.get(message.channelId);
    if (decoder === undefined) continue;
    let decoded;
    try {
      decoded = decoder.reader.readMessage(message.data);
    } catch (error) {
      problems.push(`${channel.topic}: message ${info.messages} (log time ${message.logTime}) does not decode: ${error.message}`);
      continue;
    }
    const left = message.data.byteLength - decoder.reader.lastReadByteLength();
    if (left > MAX_PADDING_BYTES) {
      problems.push(`${channel.topic}: message ${info.messages} has ${left} bytes after its last field`);
      continue;
    }
    info.decoded += 1;
    if (decoder.type === TF_TYPE) addTransforms(tree, decoded);
    if (decoder.type === MARKERS_TYPE) {
      for (const m of decoded.markers) { markerFrames.add(m.header.frame_id); markers += 1; }
    }
  }
  for (const [topic, info] of Object.entries(topics)) {
    if (info.messages !== info.expected) problems.push(`${topic}: ${info.messages} messages read, the statistics say ${info.expected}`);
    if (info.decoded !== info.messages) problems.push(`${topic}: ${info.decoded} of ${info.messages} messages decoded`);
  }
  const checked = checkTree(tree, args.root, args.frames, markerFrames);
  problems.push(...checked.problems);
  const result = {
    bag: args.bag, topics, tf_parent_of: checked.parentOf, tf_roots: checked.roots,
    markers, marker_frames: [...markerFrames].sort(), problems,
  };
  process.stdout.write(JSON.stringify(result, null, 1) + "\n");
  process.exit(problems.length === 0 ? 0 : 1);
}

main().catch((error) => {
  process.stderr.write(`check_bag: error: ${error.message}\n`);
  process.exit(2);
});
