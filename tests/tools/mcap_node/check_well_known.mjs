// Bridge.* (`marc record --foxglove`), Node side: reads one MCAP file with @mcap/core and checks
// every message of a channel in a well-known schema (json + jsonschema) against the JSON Schema
// of @foxglove/schemas. Prints { topics: { <topic>: { schema, count, errors, last } } } (for the
// path: lastPoses, the length of its last message); the errors are the first 20 found. Exits non-zero when the file does not read.
import { open } from "node:fs/promises";

import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

import { conform, readableOf, wellKnown } from "./mcap_common.mjs";

const path = process.argv[2];
if (!path) throw new Error("usage: node check_well_known.mjs FILE.mcap");
const decompressHandlers = await loadDecompressHandlers();
const handle = await open(path, "r");
const reader = await McapIndexedReader.Initialize({ readable: readableOf(handle), decompressHandlers });
const topics = {};
const definitions = new Map();
for await (const message of reader.readMessages({ validateCrcs: true })) {
  const channel = reader.channelsById.get(message.channelId);
  if (channel.messageEncoding !== "json") continue;
  const schema = reader.schemasById.get(channel.schemaId);
  if (schema.encoding !== "jsonschema") throw new Error(`${channel.topic}: schema encoding ${schema.encoding}`);
  if (!definitions.has(schema.name)) definitions.set(schema.name, wellKnown(schema.name));
  const value = JSON.parse(new TextDecoder().decode(message.data));
  const t = (topics[channel.topic] ??= { schema: schema.name, count: 0, errors: [], last: null });
  t.count += 1;
  if (t.errors.length < 20) conform(definitions.get(schema.name), value, channel.topic, t.errors);
  if (Array.isArray(value.poses)) t.lastPoses = value.poses.length;
  else t.last = value;
}
await handle.close();
process.stdout.write(JSON.stringify({ topics }) + "\n");
