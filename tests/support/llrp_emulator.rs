//! llrpkit 0.3.0's LLRP reader emulator (`pip install llrpkit==0.3.0`, Python >= 3.11) on a
//! 127.0.0.1 port, scripted with per-antenna RSSI for each tag: a real LLRP peer for the tests
//! of the device sessions, alone and in a cluster.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

use serde_json::{Value, json};

const EMULATOR: &str = r#"
import asyncio, json, sys
from llrpkit.emulator import LLRPEmulator
from llrpkit.emulator.core import EmulatedTag

async def main():
    port = int(sys.argv[1])
    tags = [EmulatedTag(epc=bytes.fromhex(t["epc"]), antennas=(t["antenna"],), rssi_dbm=t["rssi"])
            for t in json.loads(sys.argv[2])]
    async with LLRPEmulator(host="127.0.0.1", port=port, reads_per_sec=150, antenna_count=4,
                            tags=tags) as emulator:
        print("READY", emulator.port, flush=True)
        await asyncio.Event().wait()

asyncio.run(main())
"#;

/// A running emulator, killed when dropped.
pub struct Emulator(Child);

impl Emulator {
    /// Serves `script`'s (EPC, antenna, RSSI dBm) reads on `port`.
    pub fn start(port: u16, script: &[(&str, u16, f64)]) -> Self {
        let tags: Vec<Value> = script
            .iter()
            .map(|(epc, antenna, rssi)| json!({"epc": epc, "antenna": antenna, "rssi": rssi}))
            .collect();
        let mut child = Command::new("python3")
            .args([
                "-c",
                EMULATOR,
                &port.to_string(),
                &Value::from(tags).to_string(),
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("python3 runs");
        let stdout = child.stdout.take().expect("piped stdout");
        let mut line = String::new();
        BufReader::new(stdout)
            .read_line(&mut line)
            .expect("emulator prints a line");
        assert_eq!(
            line.trim(),
            format!("READY {port}"),
            "llrpkit emulator did not start"
        );
        Emulator(child)
    }

    /// The reader dies (the api tests' reconnect case; the cluster tests keep theirs).
    #[allow(dead_code)]
    pub fn kill(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Fails the test with the install command when llrpkit is missing.
pub fn require_llrpkit() {
    let found = Command::new("python3")
        .args([
            "-c",
            "import llrpkit; assert llrpkit.__version__ == '0.3.0', llrpkit.__version__",
        ])
        .status()
        .is_ok_and(|status| status.success());
    assert!(
        found,
        "this test needs llrpkit 0.3.0: pip install llrpkit==0.3.0 (Python >= 3.11)"
    );
}
