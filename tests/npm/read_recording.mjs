// Reads a real recording.mcap (teleop-sim's, a networked side's, one of a SIGKILLed side) with
// code we did not write: npm's @mcap/core and protobufjs. A complete file: McapIndexedReader
// (footer, summary and its CRC, chunk indexes), the data section's CRC (@foxglove/crc), every
// chunk's CRC (readMessages validateCrcs), the statistics against the messages read. A cut one
// (--cut: the writer was killed): McapStreamReader, CRCs checked, up to where it stops. Either
// way it lists the channels (topic, schema, encoding, messages), decodes every message with
// protobufjs from the file's own schemas, and with --csv compares the step records and the
// states with trajectory.csv row by row (its rows are every log_period_s, 9 significant digits).
//
// usage: node read_recording.mjs NPM_PREFIX FILE [--cut] [--csv TRAJECTORY_CSV]
//        [--expect TOPIC,TOPIC,...] [--json OUT.json]
import { createRequire } from "node:module";
import { open, readFile, writeFile } from "node:fs/promises";
import path from "node:path";

const args = process.argv.slice(2);
const [prefix, file] = args;
const opt = (name) => {
  const i = args.indexOf(name);
  return i < 0 ? undefined : args[i + 1];
};
const cut = args.includes("--cut");
const require = createRequire(path.join(path.resolve(prefix), "resolve-from-here.js"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { crc32 } = require("@foxglove/crc");
const protobuf = require("protobufjs");
require("protobufjs/ext/descriptor");

const problems = [];
const check = (ok, what) => {
  if (!ok) problems.push(what);
};
const bytes = await readFile(file);
console.log(`${file}: ${bytes.length} bytes${cut ? " (expected cut short)" : ""}`);

const schemas = new Map();  // id -> {name, encoding, type}
const channels = new Map(); // id -> {topic, schemaId, messageEncoding, count}
const addSchema = (s) => {
  if (schemas.has(s.id)) return;
  check(s.encoding === "protobuf", `schema ${s.name}: encoding ${s.encoding}`);
  let type = null;
  try {
    type = protobuf.Root.fromDescriptor(s.data).lookupType(s.name);
  } catch (e) {
    problems.push(`schema ${s.name}: protobufjs cannot load its FileDescriptorSet: ${e.message}`);
  }
  schemas.set(s.id, { name: s.name, encoding: s.encoding, size: s.data.length, type });
};
const addChannel = (c) => {
  if (!channels.has(c.id))
    channels.set(c.id, { topic: c.topic, schemaId: c.schemaId, messageEncoding: c.messageEncoding,
      count: 0 });
};
const opts = { longs: Number, enums: String, bytes: String, defaults: true, arrays: true };
const messages = [];  // {topic, logTime, value}
let lastLogTime = -1n;
const onMessage = (m) => {
  const ch = channels.get(m.channelId);
  if (!ch) return problems.push(`message on unknown channel ${m.channelId}`);
  ++ch.count;
  check(ch.messageEncoding === "protobuf", `${ch.topic}: message encoding ${ch.messageEncoding}`);
  const s = schemas.get(ch.schemaId);
  try {
    const value = s.type.toObject(s.type.decode(m.data), opts);
    if (/\/(step|state)$/.test(ch.topic) || ch.topic === "/session/header")
      messages.push({ topic: ch.topic, logTime: m.logTime, value });
  } catch (e) {
    problems.push(`${ch.topic} #${m.sequence}: protobufjs cannot decode it: ${e.message}`);
  }
  if (m.logTime > lastLogTime) lastLogTime = m.logTime;
};

let summary = {};
if (!cut) {
  const handle = await open(file, "r");
  const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle) });
  const dataEnd = Number(reader.footer.summaryStart) - 13;
  const dataCrc = crc32(bytes.subarray(0, dataEnd));
  check(reader.footer.summaryCrc !== 0, "no summary CRC");
  check(reader.dataSectionCrc === dataCrc, `data section CRC ${reader.dataSectionCrc} != ${dataCrc}`);
  const st = reader.statistics;
  console.log(`McapIndexedReader: profile '${reader.header.profile}', library ` +
    `'${reader.header.library}'; summary CRC 0x${reader.footer.summaryCrc.toString(16)} valid, ` +
    `data section CRC 0x${reader.dataSectionCrc.toString(16)} ${reader.dataSectionCrc === dataCrc ?
      "valid" : "WRONG"}; ${st.messageCount} messages, ${st.chunkCount} chunks ` +
    `(${reader.chunkIndexes.length} chunk indexes), log time ${st.messageStartTime} to ` +
    `${st.messageEndTime} ns`);
  for (const [id, s] of reader.schemasById) addSchema({ id, ...s });
  for (const [id, c] of reader.channelsById) addChannel({ id, ...c });
  for await (const m of reader.readMessages({ validateCrcs: true })) onMessage(m);
  for (const [id, c] of channels)
    check(Number(st.channelMessageCounts.get(id) ?? 0n) === c.count,
      `${c.topic}: statistics say ${st.channelMessageCounts.get(id)}, read ${c.count}`);
  check(Number(st.messageCount) === [...channels.values()].reduce((a, c) => a + c.count, 0),
    "statistics message count");
  summary = { complete: true, messages: Number(st.messageCount), chunks: st.chunkCount };
  await handle.close();
} else {
  const r = new McapStreamReader({ validateCrcs: true });
  let n = 0, chunks = 0, footer = false;
  const r2 = new McapStreamReader({ validateCrcs: true, includeChunks: true });
  r2.append(bytes);
  for (let rec; (rec = r2.nextRecord()); ) if (rec.type === "Chunk") ++chunks;
  r.append(bytes);
  for (let rec; (rec = r.nextRecord()); ) {
    if (rec.type === "Schema") addSchema(rec);
    else if (rec.type === "Channel") addChannel(rec);
    else if (rec.type === "Message") {
      onMessage(rec);
      ++n;
    } else if (rec.type === "Footer") footer = true;
  }
  console.log(`McapStreamReader (validateCrcs): recovered ${n} messages in ${chunks} complete ` +
    `chunks, up to log time ${lastLogTime} ns; ${r.bytesRemaining()} bytes left unparsed; ` +
    `footer ${footer ? "read" : "missing"}, done() ${r.done()}`);
  check(!r.done() && !footer, "a cut file read as complete");
  summary = { complete: false, messages: n, chunks, last_log_time_ns: `${lastLogTime}`,
    bytes_left: r.bytesRemaining() };
}

console.log("channels (topic, schema, message encoding, messages):");
for (const [id, c] of channels) {
  const s = schemas.get(c.schemaId);
  console.log(`  ${String(id).padStart(2)} ${c.topic.padEnd(16)} ${s.name.padEnd(28)} ` +
    `${c.messageEncoding} ${String(c.count).padStart(7)}   (schema ${s.encoding}, ` +
    `${s.size}-byte FileDescriptorSet)`);
}
const expect = opt("--expect");
if (expect)
  for (const t of expect.split(","))
    check([...channels.values()].some((c) => c.topic === t), `no channel ${t}`);
const header = messages.find((m) => m.topic === "/session/header");
check(header && header.value.magic === "teleop-recording", "no /session/header message");
if (header)
  console.log(`  /session/header: producer ${header.value.producer}, controller ` +
    `${header.value.controller}, dof ${header.value.dof}, sides ${header.value.sides}`);

// --- Against trajectory.csv: each step and state message whose log time is a row's t.
const csvPath = opt("--csv");
const agreement = {};
if (csvPath) {
  const lines = (await readFile(csvPath, "utf8")).trim().split("\n");
  const cols = lines[0].split(",");
  const rows = new Map();
  for (const line of lines.slice(1)) {
    const v = line.split(",").map((x) => (x === "nan" ? NaN : Number(x)));
    rows.set(Math.round(v[0] * 1e6), v); // t [us]
  }
  const col = new Map(cols.map((c, i) => [c, i]));
  let compared = 0, values = 0, maxAbs = 0, maxRel = 0, worst = "";
  const cmp = (got, want, label) => {
    ++values;
    if (Number.isNaN(want) && Number.isNaN(got)) return;
    const d = Math.abs(got - want);
    const rel = d / (1 + Math.abs(want));
    if (!(d <= maxAbs)) maxAbs = Number.isNaN(d) ? Infinity : Math.max(maxAbs, d);
    if (!(rel <= maxRel)) {
      maxRel = Number.isNaN(rel) ? Infinity : rel;
      worst = `${label}: mcap ${got}, csv ${want}`;
    }
  };
  for (const m of messages) {
    if (m.topic === "/session/header") continue;
    const t = Number(m.logTime) / 1e9;
    const row = rows.get(Math.round(t * 1e6));
    if (!row) continue;
    ++compared;
    const side = m.topic.startsWith("/master") ? "m" : "s";
    if (m.topic.endsWith("/step")) {
      cmp(m.value.t, row[0], `${m.topic} t at ${t}`);
      for (const [name, v] of Object.entries(m.value)) {
        if (name === "t") continue;
        if (Array.isArray(v)) {
          v.forEach((x, j) => {
            const c = col.get(`${name}_${j + 1}`);
            if (c !== undefined) cmp(x, row[c], `${m.topic} ${name}[${j}] at ${t}`);
            else problems.push(`${m.topic}: no column ${name}_${j + 1}`);
          });
        } else {
          const c = col.get(name);
          if (c !== undefined) cmp(v, row[c], `${m.topic} ${name} at ${t}`);
          else problems.push(`${m.topic}: no column ${name}`);
        }
      }
    } else {  // state: q, dq, ddq, tau as sent against the side's columns
      for (const f of ["q", "dq", "ddq", "tau", "wave", "energy"])
        m.value[f].forEach((x, j) => cmp(x, row[col.get(`${f}_${side}_${j + 1}`)],
          `${m.topic} ${f}[${j}] at ${t}`));
      const tSend = m.value.t_send ?? m.value.tSend;
      check(Math.abs(tSend - t) < 1e-9, `${m.topic} t_send ${tSend} at ${t}`);
    }
  }
  console.log(`trajectory.csv (${rows.size} rows): ${compared} step/state messages at its rows, ` +
    `${values} values compared; max |mcap - csv| ${maxAbs.toExponential(2)}, max relative ` +
    `${maxRel.toExponential(2)}${worst ? ` (${worst})` : ""}`);
  // A cut file (or one side's, against a merged CSV) covers fewer rows; a whole one all of them.
  check(cut ? compared > 0 : compared >= rows.size, `only ${compared} messages matched ${rows.size} rows`);
  check(maxRel <= 1e-8, `values differ from trajectory.csv by up to ${maxRel} (relative)`);
  Object.assign(agreement, { rows: rows.size, messages: compared, values, max_abs: maxAbs,
    max_rel: maxRel });
}

const out = opt("--json");
if (out)
  await writeFile(out, JSON.stringify({ file, ...summary, agreement,
    channels: [...channels.values()].map((c) => ({ topic: c.topic,
      schema: schemas.get(c.schemaId).name, encoding: c.messageEncoding, count: c.count })) },
  null, 1));
if (problems.length) {
  console.log(`FAILED: ${problems.length} problems`);
  for (const p of problems.slice(0, 30)) console.log(`  ${p}`);
  process.exit(1);
}
console.log("OK");
