// Decodes the frames written by aeroptam_mavlink_write_frames with node-mavlink (an independent
// MAVLink implementation, generated from the official XML) and checks every header and payload
// field against expected.json. Two paths: the frames file, and the same frames over UDP on
// 127.0.0.1 (sent by the C++ UdpTransport).
//
// Usage: node decode_check.mjs <writer executable> <work dir>
// Prints one line per message and a final "N passed, M failed" line; exit 0 when all pass.
import { spawn } from 'node:child_process'
import dgram from 'node:dgram'
import fs from 'node:fs'
import path from 'node:path'
import { Readable } from 'node:stream'
import {
  MavLinkPacketSplitter, MavLinkPacketParser, minimal, common, ardupilotmega,
} from 'node-mavlink'

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY, ...ardupilotmega.REGISTRY }
const [writer, workDir] = process.argv.slice(2)
if (!writer || !workDir) {
  console.error('usage: node decode_check.mjs <writer> <work dir>')
  process.exit(2)
}
fs.mkdirSync(workDir, { recursive: true })

// Decodes a list of buffers (a file's bytes, or datagrams) into packets; counts CRC errors.
function decode(buffers) {
  return new Promise((resolve, reject) => {
    let crcErrors = 0
    const packets = []
    const splitter = new MavLinkPacketSplitter({}, { onCrcError: () => { crcErrors++ } })
    const parser = splitter.pipe(new MavLinkPacketParser())
    parser.on('data', (p) => packets.push(p))
    parser.on('end', () => resolve({ packets, crcErrors }))
    parser.on('error', reject)
    Readable.from(buffers).pipe(splitter)
  })
}

function same(a, b) {
  if (Array.isArray(b)) return Array.isArray(a) && a.length === b.length && a.every((x, i) => same(x, b[i]))
  if (typeof a === 'bigint') return a.toString() === String(b)
  return a === b
}

function check(label, decoded, expected) {
  let passed = 0
  let failed = 0
  const fail = (what) => { failed++; console.log(`FAIL ${label}: ${what}`) }
  if (decoded.crcErrors !== 0) fail(`${decoded.crcErrors} frames with a CRC error`)
  if (decoded.packets.length !== expected.length) {
    fail(`decoded ${decoded.packets.length} packets, expected ${expected.length}`)
  }
  const n = Math.min(decoded.packets.length, expected.length)
  for (let i = 0; i < n; i++) {
    const p = decoded.packets[i]
    const e = expected[i]
    const errors = []
    const h = p.header
    for (const [k, v] of [['msgid', e.msgid], ['seq', e.seq], ['sysid', e.sysid], ['compid', e.compid],
      ['payloadLength', e.payload_length]]) {
      if (h[k] !== v) errors.push(`header.${k} = ${h[k]}, expected ${v}`)
    }
    if (h.magic !== 0xFD) errors.push(`magic ${h.magic}, expected 0xFD (MAVLink 2)`)
    const clazz = REGISTRY[h.msgid]
    if (!clazz) {
      errors.push(`node-mavlink has no class for message id ${h.msgid}`)
    } else {
      if (clazz.MSG_NAME !== e.name) errors.push(`name ${clazz.MSG_NAME}, expected ${e.name}`)
      const data = p.protocol.data(p.payload, clazz)
      const names = clazz.FIELDS.map((f) => f.source)
      const property = Object.fromEntries(clazz.FIELDS.map((f) => [f.source, f.name]))
      for (const [field, value] of Object.entries(e.fields)) {
        if (!names.includes(field)) { errors.push(`node-mavlink's ${e.name} has no field ${field}`); continue }
        const got = data[property[field]]
        if (!same(got, value)) errors.push(`${field} = ${got}, expected ${JSON.stringify(value)}`)
      }
      for (const field of names) {
        if (!(field in e.fields)) errors.push(`field ${field} not checked`)
      }
    }
    if (errors.length) {
      fail(`#${i} ${e.name}: ${errors.join('; ')}`)
    } else {
      passed++
      console.log(`ok ${label} #${i} ${e.name} (${Object.keys(e.fields).length} fields, ${h.payloadLength} payload bytes)`)
    }
  }
  return { passed, failed }
}

async function main() {
  // UDP receiver on an ephemeral loopback port, then run the writer (file + UDP).
  const sock = dgram.createSocket('udp4')
  const datagrams = []
  sock.on('message', (m) => datagrams.push(Buffer.from(m)))
  await new Promise((res) => sock.bind(0, '127.0.0.1', res))
  const port = sock.address().port
  const code = await new Promise((res) => {
    const child = spawn(writer, [workDir, String(port)], { stdio: 'inherit' })
    child.on('exit', (c) => res(c))
  })
  if (code !== 0) throw new Error(`writer exited with ${code}`)
  const expected = JSON.parse(fs.readFileSync(path.join(workDir, 'expected.json'), 'utf8'))
  // Bounded wait for the datagrams (loopback delivers them at once in practice).
  const deadline = Date.now() + 5000
  while (datagrams.length < expected.length && Date.now() < deadline) {
    await new Promise((res) => setImmediate(res))
  }
  sock.close()

  const fromFile = check('file', await decode([fs.readFileSync(path.join(workDir, 'frames.bin'))]), expected)
  const fromUdp = check('udp', await decode(datagrams), expected)
  const passed = fromFile.passed + fromUdp.passed
  const failed = fromFile.failed + fromUdp.failed
  console.log(`${passed} passed, ${failed} failed`)
  process.exit(failed === 0 && passed > 0 ? 0 : 1)
}

main().catch((err) => { console.error(err); console.log('0 passed, 1 failed'); process.exit(1) })
