// Reads the file teleop-mcap-npm-writer made with code we did not write: npm's @mcap/core
// (McapIndexedReader over @mcap/nodejs's FileHandleReadable, then McapStreamReader) and protobufjs,
// which decodes every message from the schema the file carries. Compares with expected.json.
// Then the other way: npm's McapWriter writes files (chunked with an attachment and metadata,
// unchunked, and a chunked one cut short) that teleop::mcap::Reader reads (WRITER_BIN --read),
// its messages decoded by protobuf in C++ and compared with what node encoded.
//
// usage: node read_mcap.mjs NPM_PREFIX OUT_DIR WRITER_BIN  (NPM_PREFIX/node_modules: the packages)
import { execFileSync } from "node:child_process";
import { createRequire } from "node:module";
import { open, readFile, writeFile } from "node:fs/promises";
import path from "node:path";

const [prefix, dir, writerBin] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(prefix), "resolve-from-here.js"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { McapWriter } = require("@mcap/core");
const { FileHandleReadable, FileHandleWritable } = require("@mcap/nodejs");
const { crc32 } = require("@foxglove/crc");
const protobuf = require("protobufjs");
require("protobufjs/ext/descriptor"); // adds Root.fromDescriptor

const expected = JSON.parse(await readFile(path.join(dir, "expected.json"), "utf8"));
const problems = [];
const check = (ok, what) => {
  if (!ok) problems.push(what);
};
const versions = [];
for (const p of ["@mcap/core", "@mcap/nodejs", "protobufjs"]) {
  const json = await readFile(path.join(prefix, "node_modules", p, "package.json"), "utf8");
  versions.push(`${p} ${JSON.parse(json).version}`);
}
console.log(`npm readers: ${versions.join(", ")}; node ${process.version}`);

// --- The whole file through the index: Initialize reads the footer, the summary (checking the
// summary CRC) and the chunk indexes.
const handle = await open(expected.file, "r");
const reader = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle) });
const bytes = await readFile(expected.file);
console.log(`McapIndexedReader: ${expected.file}, ${bytes.length} bytes; header profile ` +
  `'${reader.header.profile}', library '${reader.header.library}'`);
check(reader.footer.summaryCrc !== 0, "the footer carries no summary CRC");
console.log(`  summary CRC 0x${reader.footer.summaryCrc.toString(16)}: valid (checked by Initialize)`);
// Data End sits just before the summary: 13 bytes (opcode, length, CRC).
const dataEnd = Number(reader.footer.summaryStart) - 13;
const dataCrc = crc32(bytes.subarray(0, dataEnd));
check(reader.dataSectionCrc === dataCrc,
  `data section CRC: the file says ${reader.dataSectionCrc}, @foxglove/crc computes ${dataCrc}`);
console.log(`  data section CRC 0x${(reader.dataSectionCrc ?? 0).toString(16)}: ` +
  `${reader.dataSectionCrc === dataCrc ? "valid" : "WRONG"} (@foxglove/crc over bytes 0-${dataEnd})`);
const stats = reader.statistics;
console.log(`  statistics: ${stats.messageCount} messages, ${stats.channelCount} channels, ` +
  `${stats.schemaCount} schemas, ${stats.chunkCount} chunks; ${reader.chunkIndexes.length} chunk ` +
  `indexes; log time ${stats.messageStartTime} to ${stats.messageEndTime} ns`);
check(Number(stats.messageCount) === expected.messages, "statistics message count");
check(stats.chunkCount === expected.chunks && reader.chunkIndexes.length === expected.chunks,
  `chunks: expected ${expected.chunks}`);

// Each schema's own FileDescriptorSet, loaded by protobufjs.
const types = new Map();
for (const [id, schema] of reader.schemasById) {
  check(schema.encoding === "protobuf", `schema ${id} encoding ${schema.encoding}`);
  const root = protobuf.Root.fromDescriptor(schema.data);
  types.set(id, root.lookupType(schema.name));
}

const snake = (s) => s.replace(/[A-Z]/g, (c) => `_${c.toLowerCase()}`);
const toObject = (type, bytes) =>
  type.toObject(type.decode(bytes),
    { longs: String, enums: String, bytes: String, defaults: true, arrays: true });
// Every field of `type` in `obj` (protobufjs) against `value` (protobuf's JSON, proto names).
function compare(type, obj, value, label) {
  for (const field of type.fieldsArray) {
    const got = obj[field.name];
    const exp = field.name in value ? value[field.name] : value[snake(field.name)];
    if (got === null && exp === undefined) continue;  // an unset message field, either way
    if (JSON.stringify(got) !== JSON.stringify(exp))
      problems.push(`${label} ${field.name}: protobufjs ${JSON.stringify(got)}, ` +
        `protobuf C++ ${JSON.stringify(exp)}`);
  }
}

const want = new Map(expected.expected.map((e) => [`${e.topic}#${e.sequence}`, e]));
const counts = new Map();
let decoded = 0;
for await (const m of reader.readMessages({ validateCrcs: true })) {
  const ch = reader.channelsById.get(m.channelId);
  counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
  const e = want.get(`${ch.topic}#${m.sequence}`);
  if (!e) {
    problems.push(`unexpected message ${ch.topic} #${m.sequence}`);
    continue;
  }
  want.delete(`${ch.topic}#${m.sequence}`);
  check(m.logTime === BigInt(e.log_time), `${ch.topic} #${m.sequence}: log time ${m.logTime}`);
  check(m.publishTime === BigInt(e.publish_time),
    `${ch.topic} #${m.sequence}: publish time ${m.publishTime}`);
  const type = types.get(ch.schemaId);
  compare(type, toObject(type, m.data), e.value, `${ch.topic} #${m.sequence}`);
  ++decoded;
}
check(want.size === 0, `${want.size} messages written were not read`);
console.log(`  read ${decoded} messages with validateCrcs (every chunk CRC checked), each decoded ` +
  "by protobufjs from the file's own schema and compared field by field with what C++ wrote");
for (const [id, ch] of reader.channelsById) {
  const schema = reader.schemasById.get(ch.schemaId);
  const n = counts.get(id) ?? 0;
  const exp = expected.channels.find((c) => c.id === id);
  console.log(`  channel ${id} ${ch.topic}: schema ${schema.name} (${schema.encoding}, ` +
    `${schema.data.length}-byte FileDescriptorSet), message encoding ${ch.messageEncoding}, ` +
    `${n} messages; metadata ${JSON.stringify(Object.fromEntries(ch.metadata))}`);
  check(exp && exp.topic === ch.topic && exp.schema === schema.name && exp.count === n,
    `channel ${id} ${ch.topic}: ${n} messages, expected ${JSON.stringify(exp)}`);
  check(Number(stats.channelMessageCounts.get(id)) === n, `statistics count of channel ${id}`);
}
await handle.close();

// --- A linear read with McapStreamReader, fed 4 KiB at a time.
function stream(data) {
  const r = new McapStreamReader({ validateCrcs: true, includeChunks: true });
  const seen = { messages: 0, chunks: 0, dataEnd: undefined, footer: false };
  for (let at = 0; at < data.length; at += 4096) {
    r.append(data.subarray(at, Math.min(at + 4096, data.length)));
    for (let rec; (rec = r.nextRecord()); ) {
      if (rec.type === "Message") ++seen.messages;
      if (rec.type === "Chunk") ++seen.chunks;
      if (rec.type === "DataEnd") seen.dataEnd = rec.dataSectionCrc;
      if (rec.type === "Footer") seen.footer = true;
    }
  }
  seen.done = r.done();
  seen.left = r.bytesRemaining();
  return seen;
}
const whole = stream(bytes);
console.log(`McapStreamReader, whole file: ${whole.messages} messages in ${whole.chunks} chunks, ` +
  `footer ${whole.footer ? "read" : "missing"}, done() ${whole.done}`);
check(whole.done && whole.messages === expected.messages && whole.dataEnd === dataCrc,
  "the stream reader on the whole file");

const cut = await readFile(expected.cut.file);
const part = stream(cut);
console.log(`McapStreamReader, copy cut at byte ${cut.length} of ${bytes.length} (inside chunk ` +
  `${expected.cut.whole_chunks + 1}): recovered ${part.messages} messages in ${part.chunks} ` +
  `complete chunks (CRCs checked); ${part.left} bytes left unparsed; done() ${part.done}`);
console.log(`  teleop::mcap::Reader on the same copy: ${expected.cut.teleop_reader_status}`);
check(!part.done && part.chunks === expected.cut.whole_chunks &&
  part.messages === expected.cut.messages && part.messages === expected.cut.teleop_reader_messages,
  `the cut copy: expected ${expected.cut.messages} messages in ${expected.cut.whole_chunks} chunks`);

// --- The other way: files of npm's McapWriter read by teleop::mcap::Reader.
const schemaOf = (name) => [...reader.schemasById.values()].find((x) => x.name === name);
const stepType = types.get(schemaOf("teleop.recording.pb.LegacyStep").id);
const footerType = types.get(schemaOf("teleop.recording.pb.Footer").id);
async function writeForeign(file, options) {
  const fh = await open(file, "w");
  const w = new McapWriter({ writable: new FileHandleWritable(fh), startChannelId: 0, ...options });
  await w.start({ profile: "", library: "npm @mcap/core McapWriter" });
  const sent = [];
  const ids = {};
  for (const type of [stepType, footerType]) {
    const s = schemaOf(type.fullName.slice(1));
    const schemaId = await w.registerSchema({ name: s.name, encoding: "protobuf", data: s.data });
    ids[type.name] = await w.registerChannel({ topic: `/npm/${type.name}`, schemaId,
      messageEncoding: "protobuf", metadata: new Map([["writer", "npm"]]) });
  }
  for (let k = 0; k < 400; ++k) {
    const logTime = 1_700_000_000_000_000_000n + BigInt(k) * 1_000_000n;
    const put = async (type, fields, sequence) => {
      const data = type.encode(type.fromObject(fields)).finish();
      await w.addMessage({ channelId: ids[type.name], sequence, logTime, publishTime: logTime - 7n,
        data });
      sent.push({ channel: ids[type.name], type, sequence, logTime, data });
    };
    await put(stepType, { t: k / 1000, qm: [k, -k / 3], dqs: [Math.PI * k], remoteSeq: -k,
      modeM: k % 3, limitsS: 4294967295 - k }, k);
    if (k % 50 === 0) await put(footerType, { steps: `${k * 1000000007}` }, k / 50);
    if (k === 200) {
      await w.addAttachment({ name: "scenario.txt", logTime, createTime: logTime,
        mediaType: "text/plain", data: new TextEncoder().encode("dof: 2\n") });
      await w.addMetadata({ name: "run", metadata: new Map([["controller", "aftc"]]) });
    }
  }
  await w.end();
  await fh.close();
  return sent;
}
function teleopRead(file, label) {
  const out = `${file}.json`;
  const text = execFileSync(writerBin, ["--read", file, out], { encoding: "utf8" });
  process.stdout.write(`  ${label}: ${text.trim().replace(/^teleop::mcap::Reader, [^:]*: /, "")}\n`);
  return JSON.parse(require("node:fs").readFileSync(out, "utf8"));
}
function compareSent(got, sent, label) {
  check(got.messages.length === sent.length,
    `${label}: teleop::mcap::Reader read ${got.messages.length} messages, npm wrote ${sent.length}`);
  got.messages.forEach((m, i) => {
    const s = sent[i];
    if (!s) return;
    check(m.channel === s.channel && m.sequence === s.sequence &&
      m.log_time === `${s.logTime}` && m.publish_time === `${s.logTime - 7n}`,
      `${label} message ${i}: ${JSON.stringify(m).slice(0, 120)}`);
    if (m.value === null) problems.push(`${label} message ${i}: C++ protobuf could not parse it`);
    else compare(s.type, toObject(s.type, s.data), m.value, `${label} message ${i}`);
  });
}
console.log("teleop::mcap::Reader on files of npm's McapWriter (channel ids from 0):");
const chunkedFile = path.join(dir, "npm-chunked.mcap");
const sentChunked = await writeForeign(chunkedFile, { chunkSize: 4096 });
const chunked = teleopRead(chunkedFile, "chunked, an attachment and a metadata record");
check(chunked.complete && !chunked.truncated && chunked.chunks > 3, "the npm chunked file");
compareSent(chunked, sentChunked, "npm-chunked");
const flatFile = path.join(dir, "npm-flat.mcap");
const sentFlat = await writeForeign(flatFile, { useChunks: false });
const flat = teleopRead(flatFile, "unchunked (messages in the data section)");
check(flat.complete && flat.chunks === 0, "the npm unchunked file");
compareSent(flat, sentFlat, "npm-flat");
// Cut in the middle: teleop::mcap::Reader and McapStreamReader recover the same whole chunks.
const npmBytes = await readFile(chunkedFile);
const cutFile = path.join(dir, "npm-chunked-cut.mcap");
await writeFile(cutFile, npmBytes.subarray(0, Math.floor(npmBytes.length / 2)));
const cutNpm = stream(npmBytes.subarray(0, Math.floor(npmBytes.length / 2)));
const cutTeleop = teleopRead(cutFile, `cut at byte ${Math.floor(npmBytes.length / 2)}`);
console.log(`  McapStreamReader on the same cut: ${cutNpm.messages} messages in ${cutNpm.chunks} ` +
  "complete chunks");
check(cutTeleop.truncated && cutTeleop.messages.length === cutNpm.messages &&
  cutTeleop.chunks === cutNpm.chunks, "the cut npm file: the two readers disagree");
compareSent(cutTeleop, sentChunked.slice(0, cutNpm.messages), "npm-chunked-cut");

if (problems.length) {
  console.log(`FAILED: ${problems.length} problems`);
  for (const p of problems.slice(0, 30)) console.log(`  ${p}`);
  process.exit(1);
}
console.log("OK: npm's MCAP readers read what teleop::mcap::Writer wrote, and teleop::mcap::Reader " +
  "what npm's McapWriter wrote");
