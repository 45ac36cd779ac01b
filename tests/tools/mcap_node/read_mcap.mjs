// Record.NodeReadsOurMcap, Node side: reads each MCAP file given on the command line with the
// standard TypeScript tooling — McapIndexedReader (footer, summary, chunk indexes, CRCs) and
// McapStreamReader (record by record) from @mcap/core, zstd/lz4 from @mcap/support — decodes
// every message with @foxglove/omgidl-serialization from the file's own `omgidl` schema, and
// prints one JSON object: { "<file name>": { indexed: [...], stream: [...], statistics,
// chunks, metadata } }. Exits non-zero on any error.
import { open, readFile } from "node:fs/promises";
import { basename } from "node:path";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

import { decoderFor, plain, readableOf } from "./mcap_common.mjs";

const decompressHandlers = await loadDecompressHandlers();

function entry(message, channel, schema, reader) {
  return {
    topic: channel.topic,
    schema: schema.name,
    encoding: channel.messageEncoding,
    sequence: message.sequence,
    logTime: message.logTime.toString(),
    publishTime: message.publishTime.toString(),
    value: plain(reader.readMessage(message.data)),
  };
}

async function readIndexed(path) {
  const handle = await open(path, "r");
  try {
    const reader = await McapIndexedReader.Initialize({ readable: readableOf(handle), decompressHandlers });
    const readers = new Map();
    const messages = [];
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      const channel = reader.channelsById.get(message.channelId);
      const schema = reader.schemasById.get(channel.schemaId);
      if (!readers.has(schema.id)) readers.set(schema.id, decoderFor(schema));
      messages.push(entry(message, channel, schema, readers.get(schema.id)));
    }
    const metadata = [];
    for await (const m of reader.readMetadata()) {
      metadata.push({ name: m.name, metadata: Object.fromEntries(m.metadata) });
    }
    const st = reader.statistics;
    return {
      messages,
      statistics: plain({
        messageCount: st.messageCount,
        channelMessageCounts: Object.fromEntries(st.channelMessageCounts),
        chunkCount: st.chunkCount,
      }),
      chunks: reader.chunkIndexes.length,
      metadata,
      library: reader.header.library,
    };
  } finally {
    await handle.close();
  }
}

async function readStream(path) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(await readFile(path));
  const schemas = new Map();
  const channels = new Map();
  const readers = new Map();
  const messages = [];
  for (let record; (record = reader.nextRecord()); ) {
    if (record.type === "Schema") schemas.set(record.id, record);
    else if (record.type === "Channel") channels.set(record.id, record);
    else if (record.type === "Message") {
      const channel = channels.get(record.channelId);
      const schema = schemas.get(channel.schemaId);
      if (!readers.has(schema.id)) readers.set(schema.id, decoderFor(schema));
      messages.push(entry(record, channel, schema, readers.get(schema.id)));
    }
  }
  if (!reader.done()) throw new Error(`${path}: the stream reader did not reach the end`);
  return messages;
}

const out = {};
for (const path of process.argv.slice(2)) {
  const indexed = await readIndexed(path);
  out[basename(path)] = {
    indexed: indexed.messages,
    stream: await readStream(path),
    statistics: indexed.statistics,
    chunks: indexed.chunks,
    metadata: indexed.metadata,
    library: indexed.library,
  };
}
process.stdout.write(JSON.stringify(out, null, 1) + "\n");
