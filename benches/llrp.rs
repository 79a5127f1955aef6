//! LLRP decoding throughput in tag reads per second: RO_ACCESS_REPORTs of 100 TagReportData,
//! each with EPC-96, AntennaID, PeakRSSI, FirstSeenTimestampUTC and Impinj's centi-dBm RSSI.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use tagsight::ingest::llrp::{Epc, FrameSplitter, ReaderMessage, ReportState, TagReport};

const TAGS_PER_REPORT: usize = 100;
const REPORTS_PER_STREAM: usize = 50;

fn report(seed: u64) -> Vec<u8> {
    let tags = (0..TAGS_PER_REPORT as u64)
        .map(|i| {
            let mut epc = [0u8; 12];
            epc[..4].copy_from_slice(&[0xE2, 0x00, 0x00, 0x17]);
            epc[4..].copy_from_slice(&(seed * 1000 + i).to_be_bytes());
            TagReport {
                antenna_id: Some(1 + (i % 4) as u16),
                peak_rssi_dbm: Some(-40 - (i % 40) as i8),
                first_seen_utc_us: Some(1_700_000_000_000_000 + i * 10_000),
                impinj_peak_rssi_cdbm: Some(-4000 - (i as i16) * 37),
                ..TagReport::new(Epc::from_bytes(&epc))
            }
        })
        .collect();
    ReaderMessage::RoAccessReport { tags }.encode(seed as u32)
}

fn bench_decode(c: &mut Criterion) {
    let frame = report(1);
    let mut group = c.benchmark_group("llrp");
    group.throughput(Throughput::Elements(TAGS_PER_REPORT as u64));
    group.bench_function("decode_report_100_tags", |b| {
        b.iter(|| ReaderMessage::decode(black_box(&frame)).unwrap())
    });
    group.bench_function("decode_and_resolve_100_tags", |b| {
        let mut state = ReportState::default();
        b.iter(|| {
            let (_, message) = ReaderMessage::decode(black_box(&frame)).unwrap();
            let ReaderMessage::RoAccessReport { tags } = message else {
                unreachable!()
            };
            tags.iter()
                .map(|tag| state.resolve(tag).unwrap().rssi_dbm)
                .sum::<f64>()
        })
    });

    let stream: Vec<u8> = (0..REPORTS_PER_STREAM as u64).flat_map(report).collect();
    group.throughput(Throughput::Elements(
        (TAGS_PER_REPORT * REPORTS_PER_STREAM) as u64,
    ));
    group.bench_function("split_decode_resolve_stream_4k_chunks", |b| {
        b.iter(|| {
            let mut splitter = FrameSplitter::default();
            let mut state = ReportState::default();
            let mut reads = 0usize;
            for chunk in black_box(&stream).chunks(4096) {
                splitter.push(chunk);
                while let Some(frame) = splitter.next_frame().unwrap() {
                    if let (_, ReaderMessage::RoAccessReport { tags }) =
                        ReaderMessage::decode(&frame.bytes).unwrap()
                    {
                        reads += tags.iter().filter(|tag| state.resolve(tag).is_ok()).count();
                    }
                }
            }
            reads
        })
    });
    group.finish();
}

criterion_group!(benches, bench_decode);
criterion_main!(benches);
