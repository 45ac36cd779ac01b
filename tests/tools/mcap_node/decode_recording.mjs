// RecordLockstep.NodeDecodesTheRecording, Node side: reads one file `marc record` wrote with
// @mcap/core (McapIndexedReader through the summary, CRCs validated), decodes every message with
// @foxglove/omgidl-serialization against the `omgidl` schema text stored in the file, and prints
// one JSON object: { messages, library, topics: { <topic>: { schema, count, last } } } where
// `last` is the decoded value of the topic's last message in log-time order. Exits non-zero on
// any error (a schema that does not parse, a message that does not decode).
import { open } from "node:fs/promises";

import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

import { decoderFor, plain, readableOf } from "./mcap_common.mjs";

const path = process.argv[2];
if (!path) throw new Error("usage: node decode_recording.mjs FILE.mcap");
const decompressHandlers = await loadDecompressHandlers();
const handle = await open(path, "r");
const reader = await McapIndexedReader.Initialize({ readable: readableOf(handle), decompressHandlers });
const decoders = new Map();
const topics = {};
let messages = 0;
for await (const message of reader.readMessages({ validateCrcs: true })) {
  const channel = reader.channelsById.get(message.channelId);
  const schema = reader.schemasById.get(channel.schemaId);
  if (channel.messageEncoding !== "cdr") throw new Error(`${channel.topic}: encoding ${channel.messageEncoding}`);
  if (!decoders.has(schema.id)) decoders.set(schema.id, decoderFor(schema));
  const value = decoders.get(schema.id).readMessage(message.data);
  const t = (topics[channel.topic] ??= { schema: schema.name, count: 0, last: null });
  t.count += 1;
  t.last = plain(value);
  messages += 1;
}
await handle.close();
process.stdout.write(JSON.stringify({ messages, library: reader.header.library, topics }) + "\n");
