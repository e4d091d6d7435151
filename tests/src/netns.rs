//! Test hosts on one machine: Linux network namespaces on one bridge, a veth link each
//! (iproute2; needs root, as CI runs). A [`Lab`] makes hosts `10.X.Y.1`, `10.X.Y.2`, ... on a
//! bridge that has `10.X.Y.254` in the root namespace, runs commands inside a host, cuts and
//! heals a host's link (`ip link set ... down`), drops a share of a host's incoming packets
//! (nftables: this kernel has no `tc netem`), and adds delay through a user-space TCP relay.
//! Everything it made is removed when it is dropped, also when a test panics; namespaces left
//! by a test process that was killed are removed by the next lab.

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Duration;

/// Every name this module gives starts with this (namespaces `gnlab-<pid>-<k>-<host>`).
const PREFIX: &str = "gnlab";

/// A host of a lab.
#[derive(Clone, Debug)]
pub struct LabHost {
    pub name: String,
    pub netns: String,
    /// Its address on the lab's bridge.
    pub address: String,
    /// The veth end in the root namespace (down = the host is cut off).
    outer: String,
}

/// Hosts in network namespaces on one bridge.
pub struct Lab {
    bridge: String,
    /// The bridge's own address (the root namespace: where relays listen).
    pub gateway: String,
    pub hosts: Vec<LabHost>,
    relays: Vec<Arc<AtomicBool>>,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("ip {}: {e} (is iproute2 installed?)", args.join(" ")))?;
    if out.status.success() { Ok(()) } else { Err(format!("ip {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim())) }
}

fn pid_alive(pid: u32) -> bool {
    std::path::Path::new(&format!("/proc/{pid}")).exists()
}

/// Removes namespaces (and their bridge) of labs whose test process is gone.
fn remove_stale() {
    let Ok(out) = Command::new("ip").args(["netns", "list"]).output() else { return };
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let ns = line.split_whitespace().next().unwrap_or("");
        let mut parts = ns.split('-');
        if parts.next() != Some(PREFIX) {
            continue;
        }
        let (Some(pid), Some(k)) = (parts.next().and_then(|p| p.parse::<u32>().ok()), parts.next()) else { continue };
        if !pid_alive(pid) {
            kill_inside(ns);
            let _ = ip(&["netns", "del", ns]);
            let _ = ip(&["link", "del", &format!("gnb{pid}-{k}")]);
        }
    }
}

/// SIGKILL to every process inside namespace `ns`.
fn kill_inside(ns: &str) {
    if let Ok(out) = Command::new("ip").args(["netns", "pids", ns]).output() {
        for pid in String::from_utf8_lossy(&out.stdout).split_whitespace().filter_map(|p| p.parse::<i32>().ok()) {
            // SAFETY: kill(2) on a pid read from the kernel's list for this namespace.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    }
}

impl Lab {
    /// Makes the hosts for a test that needs them: panics if that fails as root; when not root,
    /// `None` (the caller skips, with one line saying so) unless `CI=true`, where a test that
    /// cannot run fails rather than pass silently.
    /// The test is named by its thread, as the test harness names it.
    pub fn for_test(names: &[&str]) -> Option<Self> {
        if !crate::root::may_run("its network namespaces") {
            return None;
        }
        Some(Self::new(names).unwrap_or_else(|e| panic!("making the test hosts failed (root, iproute2 and nftables needed): {e}")))
    }

    /// Makes one host per name. Fails (with what `ip` said) when not root or without iproute2.
    pub fn new(names: &[&str]) -> Result<Self, String> {
        static NEXT: AtomicU32 = AtomicU32::new(0);
        remove_stale();
        let pid = std::process::id();
        let k = NEXT.fetch_add(1, Ordering::Relaxed);
        let subnet = format!("10.{}.{}", 100 + pid % 100, (pid / 100 + k * 37) % 250);
        let bridge = format!("gnb{pid}-{k}");
        let mut lab = Self { bridge: bridge.clone(), gateway: format!("{subnet}.254"), hosts: Vec::new(), relays: Vec::new() };
        ip(&["link", "add", &bridge, "type", "bridge"])?;
        ip(&["addr", "add", &format!("{}/24", lab.gateway), "dev", &bridge])?;
        ip(&["link", "set", &bridge, "up"])?;
        for (i, name) in names.iter().enumerate() {
            let netns = format!("{PREFIX}-{pid}-{k}-{name}");
            let outer = format!("gv{pid}x{k}x{i}");
            let inner = format!("gi{pid}x{k}x{i}");
            let address = format!("{subnet}.{}", i + 1);
            ip(&["netns", "add", &netns])?;
            lab.hosts.push(LabHost { name: name.to_string(), netns: netns.clone(), address: address.clone(), outer: outer.clone() });
            ip(&["link", "add", &outer, "type", "veth", "peer", "name", &inner])?;
            ip(&["link", "set", &inner, "netns", &netns])?;
            ip(&["link", "set", &outer, "master", &bridge])?;
            ip(&["link", "set", &outer, "up"])?;
            ip(&["-n", &netns, "link", "set", &inner, "name", "eth0"])?;
            ip(&["-n", &netns, "addr", "add", &format!("{address}/24"), "dev", "eth0"])?;
            ip(&["-n", &netns, "link", "set", "eth0", "up"])?;
            ip(&["-n", &netns, "link", "set", "lo", "up"])?;
        }
        Ok(lab)
    }

    pub fn host(&self, name: &str) -> &LabHost {
        self.hosts.iter().find(|h| h.name == name).unwrap_or_else(|| panic!("no lab host {name:?}"))
    }

    /// `program args...` run inside host `name`'s namespace.
    pub fn command(&self, name: &str, program: &str) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.host(name).netns, program]);
        c
    }

    /// Cuts host `name` off the bridge (its packets go nowhere, as on a pulled cable).
    pub fn cut(&self, name: &str) -> Result<(), String> {
        ip(&["link", "set", &self.host(name).outer, "down"])
    }

    /// Plugs host `name` back in.
    pub fn heal(&self, name: &str) -> Result<(), String> {
        ip(&["link", "set", &self.host(name).outer, "up"])
    }

    /// Drops `percent` of the packets host `name` receives (0 removes the rule).
    pub fn drop_incoming(&self, name: &str, percent: u32) -> Result<(), String> {
        let ns = &self.host(name).netns;
        let nft = |script: &str| -> Result<(), String> {
            let mut child = Command::new("ip")
                .args(["netns", "exec", ns, "nft", "-f", "-"])
                .stdin(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .map_err(|e| format!("nft: {e} (is nftables installed?)"))?;
            child.stdin.take().expect("piped").write_all(script.as_bytes()).map_err(|e| e.to_string())?;
            let out = child.wait_with_output().map_err(|e| e.to_string())?;
            if out.status.success() { Ok(()) } else { Err(format!("nft: {}", String::from_utf8_lossy(&out.stderr).trim())) }
        };
        let _ = nft("delete table inet geonavlab\n");
        if percent == 0 {
            return Ok(());
        }
        nft(&format!(
            "table inet geonavlab {{\n chain input {{\n  type filter hook input priority 0; policy accept;\n  iifname \"eth0\" numgen random mod 100 < {percent} drop\n }}\n}}\n"
        ))
    }

    /// A TCP relay in the root namespace, on the bridge: connections to the returned address
    /// are forwarded to `target` with `delay` added to every chunk in each direction. It runs
    /// until the lab is dropped.
    pub fn delay_relay(&mut self, target: SocketAddr, delay: Duration) -> Result<SocketAddr, String> {
        let listener = TcpListener::bind((self.gateway.as_str(), 0)).map_err(|e| format!("relay bind: {e}"))?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;
        listener.set_nonblocking(true).map_err(|e| e.to_string())?;
        let stop = Arc::new(AtomicBool::new(false));
        self.relays.push(stop.clone());
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((client, _)) => {
                        let Ok(server) = TcpStream::connect_timeout(&target, Duration::from_secs(2)) else { continue };
                        let _ = client.set_nonblocking(false);
                        for (from, to) in [(client.try_clone(), server.try_clone()), (server.try_clone(), client.try_clone())] {
                            if let (Ok(from), Ok(to)) = (from, to) {
                                let stop = stop.clone();
                                std::thread::spawn(move || pump(from, to, delay, &stop));
                            }
                        }
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(20)),
                }
            }
        });
        Ok(addr)
    }
}

/// Copies `from` to `to`, holding every chunk `delay` before passing it on.
fn pump(mut from: TcpStream, to: TcpStream, delay: Duration, stop: &AtomicBool) {
    let (tx, rx) = std::sync::mpsc::channel::<(std::time::Instant, Vec<u8>)>();
    let writer = {
        let mut to2 = match to.try_clone() {
            Ok(t) => t,
            Err(_) => return,
        };
        std::thread::spawn(move || {
            for (due, chunk) in rx {
                let now = std::time::Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
                if to2.write_all(&chunk).is_err() {
                    break;
                }
            }
            let _ = to2.shutdown(Shutdown::Write);
        })
    };
    let mut buf = vec![0u8; 64 << 10];
    let _ = from.set_read_timeout(Some(Duration::from_millis(200)));
    while !stop.load(Ordering::Relaxed) {
        match from.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => {
                if tx.send((std::time::Instant::now() + delay, buf[..n].to_vec())).is_err() {
                    break;
                }
            }
            Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {}
            Err(_) => break,
        }
    }
    drop(tx);
    let _ = writer.join();
    let _ = to.shutdown(Shutdown::Both);
}

impl Drop for Lab {
    fn drop(&mut self) {
        for r in &self.relays {
            r.store(true, Ordering::Relaxed);
        }
        for h in &self.hosts {
            kill_inside(&h.netns);
            let _ = ip(&["netns", "del", &h.netns]);
        }
        let _ = ip(&["link", "del", &self.bridge]);
    }
}
