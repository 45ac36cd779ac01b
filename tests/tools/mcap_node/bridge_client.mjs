// Bridge.* (tests/integration/bridge_test.cpp), client side: talks to `marc bridge` with the
// Foxglove WebSocket protocol's own client library (@foxglove/ws-protocol over the `ws`
// package) and decodes with @foxglove/omgidl-serialization against the schema each channel
// advertises. Prints one JSON object on stdout; exits non-zero on an error.
//
//   node bridge_client.mjs watch URL TOPIC[,TOPIC...]
//     subscribes to the topics; beside it, a second connection subscribes to every channel and
//     vanishes after 1 s without a close (its TCP connection destroyed). Ends 4 s after the last
//     message (at least one), or after 240 s. Output: { serverInfo, channels, messages: [{ topic,
//     receive_ns (the bridge's reception), arrive_ns (here, wall clock), step, hex, value }], statuses }.
//     A channel of a well-known schema (json + jsonschema, `marc bridge --foxglove`) is decoded as
//     JSON and checked against @foxglove/schemas' definition: { topic, ..., value, schemaErrors }.
//   node bridge_client.mjs measure URL TOPIC[,TOPIC...]|*
//     the same without the second connection; * subscribes to every channel (scripts/bench bridge).
//   node bridge_client.mjs abuse URL SECONDS
//     one client sends malformed messages, one never answers pings; after SECONDS prints
//     { malformed: [status messages], silentClosedAfterMs, badStillOpen }.
//   node bridge_client.mjs stall URL SECONDS
//     subscribes to every channel of its first advertise, then reads nothing for SECONDS.
//   node bridge_client.mjs publish URL SCHEMA_FILE
//     advertises marc/mission/goal (schema marc::mission::Goal, cdr) and sends a valid goal, then a
//     goal with x = NaN, then a frame on a channel it never advertised; also advertises
//     marc/control/wheel_command, which the bridge refuses. Output: { serverInfo, statuses, sent }.
import { readFileSync } from "node:fs";

import wsProtocol from "@foxglove/ws-protocol"; // CommonJS: no named exports under Node's ESM loader
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";
import WebSocket from "ws";

import { conform, plain, wellKnown } from "./mcap_common.mjs";

const { FoxgloveClient } = wsProtocol;

const [mode, url, arg] = process.argv.slice(2);
if (!mode || !url) throw new Error("usage: node bridge_client.mjs watch|publish URL ARG");

function connect() {
  const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  return { ws, client: new FoxgloveClient({ ws }) };
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const hex = (view) => Buffer.from(view.buffer, view.byteOffset, view.byteLength).toString("hex");

async function watch(greedyBeside) {
  const want = new Set(arg.split(","));
  const all = want.has("*");
  const { client } = connect();
  const out = { serverInfo: null, channels: [], messages: [], statuses: [] };
  const readers = new Map(); // subscription id -> { topic, reader }
  let last = 0;
  client.on("serverInfo", (i) => (out.serverInfo = i));
  client.on("status", (s) => out.statuses.push(s));
  client.on("error", (e) => {
    throw e;
  });
  client.on("advertise", (channels) => {
    for (const c of channels) {
      out.channels.push({ id: c.id, topic: c.topic, encoding: c.encoding, schemaName: c.schemaName,
        schemaEncoding: c.schemaEncoding, schemaBytes: c.schema.length });
      if (!all && !want.has(c.topic)) continue;
      if (c.encoding === "json" && c.schemaEncoding === "jsonschema") {
        // A well-known schema: decoded as JSON, checked against the registry's definition.
        const definition = wellKnown(c.schemaName);
        const reader = { readMessage: (data) => JSON.parse(new TextDecoder().decode(data)), definition };
        readers.set(client.subscribe(c.id), { topic: c.topic, reader });
        continue;
      }
      if (c.encoding !== "cdr" || c.schemaEncoding !== "omgidl") throw new Error(`${c.topic}: ${c.encoding}/${c.schemaEncoding}`);
      const reader = new MessageReader(c.schemaName, parseIDL(c.schema));
      readers.set(client.subscribe(c.id), { topic: c.topic, reader });
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const r = readers.get(subscriptionId);
    if (!r) throw new Error(`a message for subscription ${subscriptionId}, which this client never made`);
    const value = r.reader.readMessage(data);
    const arrive = BigInt(Math.round((performance.timeOrigin + performance.now()) * 1000)) * 1000n;
    const m = { topic: r.topic, receive_ns: timestamp.toString(), arrive_ns: arrive.toString() };
    if (r.reader.definition) {
      m.schemaErrors = conform(r.reader.definition, value, r.topic, []);
      m.value = value;
    } else {
      Object.assign(m, { step: value.stamp.step.toString(), hex: hex(data), value: plain(value) });
    }
    out.messages.push(m);
    last = Date.now();
  });

  // The greedy client: every channel, then gone without a close.
  let greedyMessages = 0;
  if (greedyBeside) {
    const greedy = connect();
    greedy.client.on("advertise", (channels) => channels.forEach((c) => greedy.client.subscribe(c.id)));
    greedy.client.on("message", () => (greedyMessages += 1));
    greedy.client.on("error", () => {});
    setTimeout(() => greedy.ws._socket?.destroy(), 1000);
  }

  const started = Date.now();
  while (Date.now() - started < 240000) {
    await sleep(100);
    if (last > 0 && Date.now() - last > 4000) break;
  }
  out.greedyMessages = greedyMessages;
  client.close();
  process.stdout.write(JSON.stringify(out) + "\n");
}

async function publish() {
  const schema = readFileSync(arg, "utf8");
  const writer = new MessageWriter("marc::mission::Goal", parseIDL(schema));
  const { client } = connect();
  const out = { serverInfo: null, statuses: [], sent: [] };
  client.on("status", (s) => out.statuses.push(s));
  client.on("error", (e) => {
    throw e;
  });
  await new Promise((resolve) => client.on("serverInfo", (i) => resolve((out.serverInfo = i))));
  const goal = client.advertise({ topic: "marc/mission/goal", encoding: "cdr", schemaName: "marc::mission::Goal" });
  client.advertise({ topic: "marc/control/wheel_command", encoding: "cdr", schemaName: "marc::control::WheelCommand" });
  await sleep(300);
  const valid = { stamp: { step: 0n, sim_time: 0 }, id: 7, x: 12.5, y: -3.25, tolerance: 0.5 };
  // Sent a few times: the echoing reader may match the bridge's writer after the first.
  for (let i = 0; i < 10; ++i) {
    client.sendMessage(goal, writer.writeMessage(valid));
    out.sent.push("valid");
    await sleep(200);
  }
  client.sendMessage(goal, writer.writeMessage({ ...valid, x: NaN }));
  out.sent.push("nan");
  client.sendMessage(goal + 100, writer.writeMessage(valid));
  out.sent.push("unadvertised");
  await sleep(1000);
  client.close();
  process.stdout.write(JSON.stringify(out, (k, v) => (typeof v === "bigint" ? v.toString() : v)) + "\n");
}

// Two clients that misbehave, each in its own way; prints what happened to each.
async function abuse() {
  const out = { malformed: [], silentClosedAfterMs: -1 };
  // 1. Malformed messages: each must come back as a status error, the connection kept.
  const bad = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  bad.on("message", (data, isBinary) => {
    if (isBinary) return;
    const m = JSON.parse(data.toString());
    if (m.op === "status") out.malformed.push(m.message);
  });
  await new Promise((r) => bad.on("open", r));
  bad.send("not json at all");
  bad.send(JSON.stringify({ op: "nope" }));
  bad.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: 99999 }] }));
  bad.send(Buffer.from([5]));
  // 2. A client that never answers pings (no close, its TCP connection stays open).
  const silent = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], { autoPong: false });
  const opened = Date.now();
  silent.on("close", () => (out.silentClosedAfterMs = Date.now() - opened));
  silent.on("error", () => {});
  const started = Date.now();
  while (Date.now() - started < Number(arg) * 1000) await sleep(100);
  out.badStillOpen = bad.readyState === WebSocket.OPEN;
  bad.close();
  process.stdout.write(JSON.stringify(out) + "\n");
}

// A client that subscribes to every channel of its first advertise and then reads nothing:
// its event loop blocked for SECONDS (pausing the socket is not enough: ws resumes it).
async function stall() {
  const { client } = connect();
  let subscribed = 0;
  client.on("error", () => {});
  await new Promise((resolve) =>
    client.on("advertise", (channels) => {
      channels.forEach((c) => client.subscribe(c.id));
      subscribed += channels.length;
      resolve();
    }),
  );
  await sleep(200); // the subscriptions go out
  const until = Date.now() + Number(arg) * 1000;
  while (Date.now() < until) {
    // busy: nothing is read from the socket
  }
  process.stdout.write(JSON.stringify({ subscribed }) + "\n");
}

if (mode === "watch") await watch(true);
else if (mode === "stall") await stall();
else if (mode === "abuse") await abuse();
else if (mode === "measure") await watch(false);
else if (mode === "publish") await publish();
else throw new Error(`unknown mode ${mode}`);
process.exit(0);
