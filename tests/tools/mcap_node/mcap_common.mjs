// Shared by read_mcap.mjs and decode_recording.mjs: JSON-safe values, an omgidl decoder per
// schema, and an @mcap/core IReadable over a file handle.
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

export function plain(value) {
  if (typeof value === "bigint") return value.toString();
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

export function decoderFor(schema) {
  if (schema.encoding !== "omgidl") throw new Error(`${schema.name}: unexpected schema encoding ${schema.encoding}`);
  return new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data)));
}

export function readableOf(handle) {
  return {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, size) => {
      const buf = new Uint8Array(Number(size));
      const { bytesRead } = await handle.read(buf, 0, buf.length, Number(offset));
      if (bytesRead !== buf.length) throw new Error(`short read at ${offset}`);
      return buf;
    },
  };
}
