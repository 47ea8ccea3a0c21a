// Reads one rosbag2 MCAP file with Foxglove's TypeScript readers, as Foxglove / Lichtblick
// open a bag: @mcap/core's indexed reader (summary, chunk indexes, CRCs) with the zstd and
// lz4 decompressors Foxglove uses, @foxglove/rosmsg's ros2msg parser on each schema and
// @foxglove/rosmsg2-serialization's CDR reader on every message.
// Usage: node read_bag.js BAG.mcap  -> one JSON line: counts per topic, first and last
// decoded JointState / Odometry fields, publish/log time order.
"use strict";
const fs = require("node:fs/promises");
const { McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
const zstd = require("@foxglove/wasm-zstd");
const lz4 = require("@foxglove/wasm-lz4");

async function main() {
  await zstd.isLoaded;
  await lz4.isLoaded;
  const handle = await fs.open(process.argv[2], "r");
  const reader = await McapIndexedReader.Initialize({
    readable: new FileHandleReadable(handle),
    decompressHandlers: {
      zstd: (data, size) => zstd.decompress(data, Number(size)),
      lz4: (data, size) => lz4(data, Number(size)),
    },
  });
  const readers = new Map();
  for (const [id, schema] of reader.schemasById) {
    if (schema.encoding !== "ros2msg") throw new Error(`schema ${schema.name}: ${schema.encoding}`);
    const text = new TextDecoder().decode(schema.data);
    readers.set(id, new MessageReader(parse(text, { ros2: true })));
  }
  const out = { profile: reader.header.profile, counts: {}, publish_before_log: true, first: {}, last: {} };
  for await (const msg of reader.readMessages()) {
    const channel = reader.channelsById.get(msg.channelId);
    const decoded = readers.get(channel.schemaId).readMessage(msg.data);
    out.counts[channel.topic] = (out.counts[channel.topic] ?? 0) + 1;
    if (msg.publishTime > msg.logTime) out.publish_before_log = false;
    let fields = null;
    if (channel.topic.endsWith("/joint_states")) {
      fields = { name: decoded.name, position: Array.from(decoded.position) };
    } else if (channel.topic.endsWith("/odom")) {
      const p = decoded.pose.pose.position;
      fields = { frame_id: decoded.header.frame_id, x: p.x, y: p.y };
    }
    if (fields) {
      out.first[channel.topic] ??= fields;
      out.last[channel.topic] = fields;
    }
  }
  await handle.close();
  process.stdout.write(JSON.stringify(out) + "\n");
}

main().catch((err) => {
  process.stderr.write(String(err?.stack ?? err) + "\n");
  process.exit(1);
});
