// Shared by read_mcap.mjs, decode_recording.mjs, bridge_client.mjs and check_well_known.mjs:
// JSON-safe values, an omgidl decoder per schema, an @mcap/core IReadable over a file handle,
// and Foxglove's well-known JSON Schemas (@foxglove/schemas) with a check of a value against one.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { dirname, join } from "node:path";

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

// The well-known schemas' own JSON Schema definitions, from the registry's @foxglove/schemas.
// Resolved when first asked for: the MCAP readers do not need the package.
export function wellKnown(name) {
  const dir = join(dirname(createRequire(import.meta.url).resolve("@foxglove/schemas/package.json")),
    "schemas/jsonschema");
  return JSON.parse(readFileSync(join(dir, `${name.replace(/^foxglove\./, "")}.json`), "utf8"));
}
// What a value lacks or has wrong against a JSON Schema (the keywords those files use).
export function conform(schema, value, path, errors) {
  const t = schema.type;
  if (schema.enum && !schema.enum.includes(value)) errors.push(`${path}: ${value} not in ${schema.enum}`);
  if (t === "object") {
    if (typeof value !== "object" || value === null || Array.isArray(value)) return errors.push(`${path}: not an object`);
    for (const [k, sub] of Object.entries(schema.properties ?? {})) {
      if (!(k in value)) errors.push(`${path}.${k}: missing`);
      else conform(sub, value[k], `${path}.${k}`, errors);
    }
    for (const k of Object.keys(value)) if (!(k in (schema.properties ?? {}))) errors.push(`${path}.${k}: not in the schema`);
  } else if (t === "array") {
    if (!Array.isArray(value)) return errors.push(`${path}: not an array`);
    if (schema.minItems !== undefined && value.length < schema.minItems) errors.push(`${path}: under ${schema.minItems} items`);
    value.forEach((v, i) => conform(schema.items, v, `${path}[${i}]`, errors));
  } else if (t === "number" && typeof value !== "number") errors.push(`${path}: not a number`);
  else if (t === "integer" && !Number.isInteger(value)) errors.push(`${path}: not an integer`);
  else if (t === "string" && typeof value !== "string") errors.push(`${path}: not a string`);
  return errors;
}
