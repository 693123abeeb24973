// Read an MCAP file with Foxglove's own libraries and print what they see, as JSON.
// usage: node read_bag.mjs FILE.mcap
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const plain = (_key, value) =>
  typeof value === "bigint" ? Number(value) : ArrayBuffer.isView(value) ? Array.from(value) : value;

const handle = await open(process.argv[2], "r");
const reader = await McapIndexedReader.Initialize({
  readable: new FileHandleReadable(handle),
  decompressHandlers: await loadDecompressHandlers(),
});
const decoders = new Map();
for (const [id, schema] of reader.schemasById) {
  const text = new TextDecoder().decode(schema.data);
  decoders.set(id, new MessageReader(parse(text, { ros2: true })));
}
const topics = {};
for (const channel of reader.channelsById.values()) {
  topics[channel.topic] = {
    type: reader.schemasById.get(channel.schemaId).name,
    schema_encoding: reader.schemasById.get(channel.schemaId).encoding,
    message_encoding: channel.messageEncoding,
    metadata_keys: [...channel.metadata.keys()].sort(),
    count: 0,
    first: null,
    last: null,
  };
}
for await (const message of reader.readMessages()) {
  const channel = reader.channelsById.get(message.channelId);
  const decoded = decoders.get(channel.schemaId).readMessage(message.data);
  const entry = topics[channel.topic];
  entry.count += 1;
  if (entry.first === null) entry.first = decoded;
  entry.last = decoded;
}
console.log(JSON.stringify({
  profile: reader.header.profile,
  message_count: Number(reader.statistics?.messageCount ?? -1),
  chunk_compression: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
  topics,
}, plain));
await handle.close();
