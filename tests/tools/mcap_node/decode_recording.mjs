// RecordLockstep.NodeDecodesTheRecording, Node side: reads one file `marc record` wrote with
// @mcap/core (McapIndexedReader through the summary, CRCs validated), decodes every message with
// @foxglove/omgidl-serialization against the `omgidl` schema text stored in the file, and prints
// one JSON object: { messages, library, topics: { <topic>: { schema, count, last } } } where
// `last` is the decoded value of the topic's last message in log-time order. Exits non-zero on
// any error (a schema that does not parse, a message that does not decode).
import { open } from "node:fs/promises";

import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

function plain(value) {
  if (typeof value === "bigint") return value.toString();
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

const path = process.argv[2];
if (!path) throw new Error("usage: node decode_recording.mjs FILE.mcap");
const decompressHandlers = await loadDecompressHandlers();
const handle = await open(path, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, size) => {
    const buf = new Uint8Array(Number(size));
    const { bytesRead } = await handle.read(buf, 0, buf.length, Number(offset));
    if (bytesRead !== buf.length) throw new Error(`short read at ${offset}`);
    return buf;
  },
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
const decoders = new Map();
const topics = {};
let messages = 0;
for await (const message of reader.readMessages({ validateCrcs: true })) {
  const channel = reader.channelsById.get(message.channelId);
  const schema = reader.schemasById.get(channel.schemaId);
  if (channel.messageEncoding !== "cdr") throw new Error(`${channel.topic}: encoding ${channel.messageEncoding}`);
  if (schema.encoding !== "omgidl") throw new Error(`${schema.name}: schema encoding ${schema.encoding}`);
  if (!decoders.has(schema.id)) {
    decoders.set(schema.id, new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data))));
  }
  const value = decoders.get(schema.id).readMessage(message.data);
  const t = (topics[channel.topic] ??= { schema: schema.name, count: 0, last: null });
  t.count += 1;
  t.last = plain(value);
  messages += 1;
}
await handle.close();
process.stdout.write(JSON.stringify({ messages, library: reader.header.library, topics }) + "\n");
