// A live teleop-monitor read by code we did not write: @foxglove/ws-protocol's FoxgloveClient (over
// the `ws` package) connects with the subprotocol foxglove.websocket.v1, subscribes to every
// channel the monitor advertises, and decodes every message with protobufjs from the advertised
// schema alone (a base64 FileDescriptorSet, protobufjs/ext/descriptor's Root.fromDescriptor).
//
//   node foxglove_client.mjs NPM_PREFIX URL SECONDS OUT_DIR
//
// Prints one JSON object: serverInfo, per channel its topic, schema, messages, rate over the
// subscription, decode errors, and the checks made on the stream itself (log time = t_send, the
// frames' joint angles against the state's q at the same seq). Writes OUT_DIR/<side>_state.csv
// (n,t_s,seq,q0,...,side,mode: the columns teleop-ws-probe compare reads) for the comparison with
// the side's recording. Exit 0 when every channel's messages decoded, 1 otherwise.
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";

const [prefix, url, secondsArg, outDir] = process.argv.slice(2);
if (!prefix || !url || !secondsArg || !outDir) {
  console.error("usage: node foxglove_client.mjs NPM_PREFIX URL SECONDS OUT_DIR");
  process.exit(2);
}
const require = createRequire(path.join(path.resolve(prefix), "node_modules", "x.js"));
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");

const seconds = Number(secondsArg);
fs.mkdirSync(outDir, { recursive: true });
const client = new FoxgloveClient({
  ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
});

let serverInfo = null;
let protocol = null;
const channels = new Map(); // channel id -> {topic, schemaName, type, messages, errors, ...}
const bySubscription = new Map(); // subscription id -> channel
const csv = { master: [], slave: [] };
const stateQ = { master: new Map(), slave: new Map() }; // seq -> q (for the frames' check)
const tfChecks = { compared: 0, worst: 0 };
const timeChecks = { compared: 0, mismatched: 0 };
// Steps missing between two consecutive state messages of a side (the monitor did not get them
// off DDS, or dropped them for this client), by second since the subscription.
const gaps = { master: { missing: 0, by_second: [] }, slave: { missing: 0, by_second: [] } };
const lastSeq = { master: null, slave: null };
const problems = [];
let tStart = null;
const tProcess = process.hrtime.bigint();

client.on("open", () => {});
client.on("error", (e) => problems.push(`client error: ${e && e.message ? e.message : e}`));
client.on("serverInfo", (info) => {
  serverInfo = info;
});
client.on("status", (s) => problems.push(`status from the server: ${s.level} ${s.message}`));
client.on("advertise", (advertised) => {
  for (const ch of advertised) {
    const entry = {
      id: ch.id, topic: ch.topic, schemaName: ch.schemaName, encoding: ch.encoding,
      schemaEncoding: ch.schemaEncoding, messages: 0, errors: 0, first: null, last: null,
      bytes: 0,
    };
    try {
      if (ch.encoding !== "protobuf") throw new Error(`encoding ${ch.encoding}`);
      const set = descriptor.FileDescriptorSet.decode(Buffer.from(ch.schema, "base64"));
      const root = protobuf.Root.fromDescriptor(set);
      entry.type = root.lookupType(ch.schemaName);
      entry.files = set.file.map((f) => f.name);
    } catch (e) {
      problems.push(`${ch.topic}: schema ${ch.schemaName} does not load: ${e.message}`);
    }
    channels.set(ch.id, entry);
    if (entry.type) {
      const sub = client.subscribe(ch.id);
      bySubscription.set(sub, entry);
      entry.subscribedAt = process.hrtime.bigint();
    }
  }
  if (tStart === null) tStart = process.hrtime.bigint();
});

function sideOf(topic) {
  return topic.startsWith("/master/") ? "master" : topic.startsWith("/slave/") ? "slave" : null;
}

client.on("message", ({ subscriptionId, timestamp, data }) => {
  const ch = bySubscription.get(subscriptionId);
  if (!ch) {
    problems.push(`a message for subscription ${subscriptionId}, never made`);
    return;
  }
  const now = process.hrtime.bigint();
  if (ch.first === null) ch.first = now;
  ch.last = now;
  ch.bytes += data.byteLength;
  let m;
  try {
    m = ch.type.toObject(
      ch.type.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength)),
      { longs: Number, defaults: true });
  } catch (e) {
    ++ch.errors;
    if (ch.errors <= 3) problems.push(`${ch.topic}: a message does not decode: ${e.message}`);
    return;
  }
  ++ch.messages;
  const side = sideOf(ch.topic);
  if (ch.topic.endsWith("/state")) {
    // log time = the step's session time, as in the recording
    ++timeChecks.compared;
    if (Math.abs(Number(timestamp) * 1e-9 - m.tSend) > 1e-9) ++timeChecks.mismatched;
    const mode = m.flags & 1 ? "hold" : m.flags & 4 ? "resuming" : "plain";
    if (lastSeq[side] !== null && m.seq > lastSeq[side] + 1) {
      const n = m.seq - lastSeq[side] - 1;
      gaps[side].missing += n;
      const sec = Math.floor(Number(now - ch.subscribedAt) * 1e-9);
      while (gaps[side].by_second.length <= sec) gaps[side].by_second.push(0);
      gaps[side].by_second[sec] += n;
    }
    lastSeq[side] = m.seq;
    csv[side].push(`${ch.messages},${m.tSend},${m.seq},${m.q.join(",")},${side},${mode}`);
    stateQ[side].set(m.seq, m.q);
  } else if (ch.topic.endsWith("/tf")) {
    // The frames' joint rotations (about z, link1 ... linkN) against q at the same time.
    const seq = Math.round(Number(timestamp) / 1e6);
    const q = stateQ[side].get(seq);
    if (q) {
      const links = m.transforms.filter((t) => /\/link\d+$/.test(t.childFrameId));
      links.forEach((t, j) => {
        const angle = 2 * Math.atan2(t.rotation.z, t.rotation.w);
        const d = Math.abs(Math.atan2(Math.sin(angle - q[j]), Math.cos(angle - q[j])));
        tfChecks.worst = Math.max(tfChecks.worst, d);
      });
      ++tfChecks.compared;
    }
  }
});

let closed = false;
client.on("close", (e) => {
  closed = true;
  if (!finished) problems.push(`the server closed the connection early (${e && e.code})`);
});

let finished = false;
setTimeout(() => {
  finished = true;
  client.close();
  const out = {
    url, protocol: FoxgloveClient.SUPPORTED_SUBPROTOCOL, seconds, serverInfo,
    channels: [...channels.values()].map((c) => {
      const span = c.first !== null && c.subscribedAt ? Number(process.hrtime.bigint() - c.subscribedAt) * 1e-9 : 0;
      return {
        id: c.id, topic: c.topic, schemaName: c.schemaName, schemaFiles: c.files,
        messages: c.messages, decode_errors: c.errors, rate_hz: span > 0 ? c.messages / span : 0,
        bytes: c.bytes,
      };
    }),
    log_time_checks: timeChecks,
    state_gaps: gaps,
    tf_vs_state: { frames_compared: tfChecks.compared, max_abs_diff_rad: tfChecks.worst },
    // This process's own CPU over its run (user + system), e.g. beside the pair on one host.
    client_cpu_percent_of_one_core: (() => {
      const u = process.cpuUsage();
      return (100 * (u.user + u.system) * 1e-6) / (Number(process.hrtime.bigint() - tProcess) * 1e-9);
    })(),
    problems,
  };
  for (const side of ["master", "slave"]) {
    fs.writeFileSync(path.join(outDir, `${side}_state.csv`),
      "n,t_s,seq,q...,side,mode\n" + csv[side].join("\n") + "\n");
  }
  fs.writeFileSync(path.join(outDir, "client.json"), JSON.stringify(out, null, 2) + "\n");
  console.log(JSON.stringify(out, null, 1));
  const ok = serverInfo !== null && channels.size > 0 && problems.length === 0 &&
    [...channels.values()].every((c) => c.type && c.errors === 0);
  setTimeout(() => process.exit(ok ? 0 : 1), 100);
}, seconds * 1000);
