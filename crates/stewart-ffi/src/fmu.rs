//! Packing the plant FMU: `modelDescription.xml`, the shared library as
//! `binaries/linux64/stewart_plant.so` and `resources/plant.toml` (the
//! preset), in a zip archive of stored entries.

use crate::fmi2::model_description;
use std::path::Path;
use stewart_sim::config::RunConfig;

/// The FMU's model identifier: the name of its shared library.
pub const MODEL_IDENTIFIER: &str = "stewart_plant";

/// FNV-1a over `bytes` from `seed`.
fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(seed, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// A GUID determined by the FMU's description and resources: another
/// parameter set gives another GUID, the same one the same.
fn guid(content: &str) -> String {
    let a = fnv1a(0xcbf2_9ce4_8422_2325, content.as_bytes());
    let b = fnv1a(0x8422_2325_cbf2_9ce4, content.as_bytes());
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The preset of `config` as the resource the FMU reads at instantiation.
fn plant_toml(config: &RunConfig) -> String {
    let mut text = format!("preset = {:?}\n", config.preset);
    if let Some(deg) = config.theta_s_deg {
        text.push_str(&format!("theta_s_deg = {deg:?}\n"));
    }
    text
}

/// Write the plant FMU of `config`'s preset to `out`, with `library` (this
/// crate's shared library) as its binary.
pub fn write_plant_fmu(config: &RunConfig, library: &Path, out: &Path) -> Result<(), String> {
    let toml = plant_toml(config);
    // the preset must build: its errors are the options' own
    RunConfig::from_toml(&toml).map_err(|e| e.to_string())?.base_plant().map_err(|e| e.to_string())?;
    let unsigned = model_description(config, "", MODEL_IDENTIFIER)?;
    let xml = model_description(config, &guid(&(unsigned + &toml)), MODEL_IDENTIFIER)?;
    let binary = std::fs::read(library).map_err(|e| format!("cannot read {}: {e}", library.display()))?;
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), &binary),
        ("resources/plant.toml".into(), toml.as_bytes()),
    ];
    let zip = stored_zip(&entries)?;
    let partial = out.with_extension("fmu.partial");
    std::fs::write(&partial, zip).map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
    std::fs::rename(&partial, out).map_err(|e| format!("cannot write {}: {e}", out.display()))
}

fn crc32(bytes: &[u8]) -> u32 {
    let table: [u32; 256] =
        std::array::from_fn(|n| (0..8).fold(n as u32, |c, _| if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 }));
    !bytes.iter().fold(!0u32, |c, b| table[((c ^ u32::from(*b)) & 0xff) as usize] ^ (c >> 8))
}

/// A zip archive (PKWARE APPNOTE 4.3: local headers, central directory, end
/// record) of uncompressed entries, without the 4 GiB extensions.
fn stored_zip(entries: &[(String, &[u8])]) -> Result<Vec<u8>, String> {
    let mut zip = Vec::new();
    let mut central = Vec::new();
    let u16le = |v: &mut Vec<u8>, x: u16| v.extend_from_slice(&x.to_le_bytes());
    let u32le = |v: &mut Vec<u8>, x: u32| v.extend_from_slice(&x.to_le_bytes());
    let too_big = |what: &str| format!("{what} is too large for a zip archive without the 4 GiB extensions");
    for (name, data) in entries {
        let size = u32::try_from(data.len()).map_err(|_| too_big(name))?;
        let offset = u32::try_from(zip.len()).map_err(|_| too_big("the FMU"))?;
        let crc = crc32(data);
        // 1980-01-01 00:00: the same bytes for the same content
        let (time, date) = (0u16, (1 << 5) | 1);
        u32le(&mut zip, 0x0403_4b50);
        for x in [20u16, 0, 0, time, date] {
            u16le(&mut zip, x);
        }
        for x in [crc, size, size] {
            u32le(&mut zip, x);
        }
        u16le(&mut zip, name.len() as u16);
        u16le(&mut zip, 0);
        zip.extend_from_slice(name.as_bytes());
        zip.extend_from_slice(data);

        u32le(&mut central, 0x0201_4b50);
        for x in [20u16, 20, 0, 0, time, date] {
            u16le(&mut central, x);
        }
        for x in [crc, size, size] {
            u32le(&mut central, x);
        }
        for x in [name.len() as u16, 0, 0, 0, 0] {
            u16le(&mut central, x);
        }
        u32le(&mut central, 0);
        u32le(&mut central, offset);
        central.extend_from_slice(name.as_bytes());
    }
    let central_offset = u32::try_from(zip.len()).map_err(|_| too_big("the FMU"))?;
    let central_size = central.len() as u32;
    zip.extend_from_slice(&central);
    u32le(&mut zip, 0x0605_4b50);
    for x in [0u16, 0, entries.len() as u16, entries.len() as u16] {
        u16le(&mut zip, x);
    }
    u32le(&mut zip, central_size);
    u32le(&mut zip, central_offset);
    u16le(&mut zip, 0);
    Ok(zip)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_is_the_standard_one() {
        // the check value of CRC-32/ISO-HDLC
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
    }

    #[test]
    fn the_guid_follows_the_content() {
        let g = guid("a");
        assert_eq!(g.len(), 38);
        assert_eq!(g, guid("a"));
        assert_ne!(g, guid("b"));
    }
}
