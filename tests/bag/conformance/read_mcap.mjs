// The reference readers on one of our recordings: @mcap/core reads the file (summary, chunk
// and message indexes through McapIndexedReader; every record with CRCs checked through
// McapStreamReader), and @foxglove/rosmsg2-serialization decodes every message from the
// ros2msg schema embedded in the file. Prints one JSON document for the C++ test to compare
// with what it published; exits 1 with the reader's error on a file they reject.
//   node read_mcap.mjs FILE.mcap --source REPO
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';

const file = process.argv[2];
const sourceAt = process.argv.indexOf('--source');
const source = path.resolve(sourceAt > 0 ? process.argv[sourceAt + 1] : '.');
const require = createRequire(path.join(source, 'web', 'package.json'));
const { McapIndexedReader, McapStreamReader } = await import(require.resolve('@mcap/core'));
const { MessageReader } = await import(require.resolve('@foxglove/rosmsg2-serialization'));
const { parse } = await import(require.resolve('@foxglove/rosmsg'));
const fzstd = await import(require.resolve('fzstd'));
const lz4 = require('lz4js');

const decompressHandlers = {
  zstd: (buffer, size) => fzstd.decompress(buffer, new Uint8Array(Number(size))),
  lz4: (buffer) => Uint8Array.from(lz4.decompress(buffer)),
};

const bytes = fs.readFileSync(file);
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, size) => new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(size)),
};

// JSON of decoded values: bigints as strings, typed arrays as plain arrays.
function plain(value) {
  if (typeof value === 'bigint') return value.toString();
  if (ArrayBuffer.isView(value)) return Array.from(value, (v) => (typeof v === 'bigint' ? v.toString() : v));
  if (Array.isArray(value)) return value.map(plain);
  if (value && typeof value === 'object') {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

function streamRecordCounts() {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.length));
  const counts = {};
  for (let record; (record = reader.nextRecord()) !== undefined;) counts[record.type] = (counts[record.type] ?? 0) + 1;
  if (!reader.done()) throw new Error('the stream reader did not reach the end of the file');
  return counts;
}

async function main() {
  const records = streamRecordCounts();
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const decoders = new Map();
  const channels = [];
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    decoders.set(id, new MessageReader(parse(new TextDecoder().decode(schema.data), { ros2: true })));
    channels.push({ id, topic: channel.topic, messageEncoding: channel.messageEncoding, schemaName: schema.name,
                    schemaEncoding: schema.encoding, metadata: Object.fromEntries(channel.metadata) });
  }
  const messages = [];
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(message.channelId);
    messages.push({ topic: channel.topic, sequence: message.sequence, logTime: message.logTime.toString(),
                    publishTime: message.publishTime.toString(),
                    value: plain(decoders.get(message.channelId).readMessage(message.data)) });
  }
  const stats = reader.statistics;
  console.log(JSON.stringify({
    profile: reader.header.profile, library: reader.header.library, records, channels, messages,
    statistics: stats && { messageCount: stats.messageCount.toString(), chunkCount: stats.chunkCount,
                           channelMessageCounts: Object.fromEntries([...stats.channelMessageCounts].map(([k, v]) => [k, v.toString()])) },
    chunkIndexes: reader.chunkIndexes.length,
  }));
}

main().catch((error) => { console.error(`reference reader: ${error.message}`); process.exit(1); });
