#include "experiment/mp4_info.hpp"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <vector>

#include "core/error.hpp"

namespace natlab::experiment {
namespace {

using Bytes = std::vector<unsigned char>;

std::uint64_t be(const unsigned char* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return v;
}

struct Box {
  std::string type;
  std::size_t begin = 0, end = 0;  // payload [begin, end) in the buffer
};

// The boxes in buf[begin, end), in order; a box whose size runs past `end` is an error.
std::vector<Box> boxes(const Bytes& buf, std::size_t begin, std::size_t end,
                       const std::string& path) {
  std::vector<Box> out;
  std::size_t at = begin;
  while (at + 8 <= end) {
    std::uint64_t size = be(&buf[at], 4);
    std::size_t header = 8;
    if (size == 1) {
      if (at + 16 > end) break;
      size = be(&buf[at + 8], 8);
      header = 16;
    } else if (size == 0) {
      size = end - at;
    }
    if (size < header || size > end - at)
      throw Error(path + ": not a whole MP4 file (a box runs past its end)");
    out.push_back({std::string(reinterpret_cast<const char*>(&buf[at + 4]), 4), at + header,
                   at + static_cast<std::size_t>(size)});
    at += static_cast<std::size_t>(size);
  }
  return out;
}

const Box* find(const std::vector<Box>& list, const char* type) {
  for (const auto& b : list)
    if (b.type == type) return &b;
  return nullptr;
}

}  // namespace

Mp4Info probe_mp4(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error("cannot open " + path);
  const std::uint64_t file_size = static_cast<std::uint64_t>(in.tellg());
  // Top-level boxes: read every header (a box that runs past the end is a file cut off while it
  // was written), skip mdat, keep moov.
  Bytes moov;
  bool ftyp = false;
  std::uint64_t at = 0;
  while (at < file_size) {
    unsigned char h[16];
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(reinterpret_cast<char*>(h), 8)) break;
    std::uint64_t size = be(h, 4);
    std::uint64_t header = 8;
    if (size == 1) {
      if (!in.read(reinterpret_cast<char*>(h + 8), 8)) break;
      size = be(h + 8, 8);
      header = 16;
    }
    const std::string type(reinterpret_cast<const char*>(h + 4), 4);
    if (at == 0 && type != "ftyp")
      throw Error(path + ": not an MP4 file (it does not begin with an ftyp box)");
    if (type == "ftyp") ftyp = true;
    if (size == 0) size = file_size - at;  // to the end of the file
    if (size < header || size > file_size - at)
      throw Error(path + ": not a whole MP4 file (its " + type +
                  " box runs past the end of the file: cut off while it was written?)");
    if (type == "moov") {
      if (size > (256u << 20)) throw Error(path + ": its moov box is implausibly large");
      moov.resize(static_cast<std::size_t>(size - header));
      if (!in.read(reinterpret_cast<char*>(moov.data()), static_cast<std::streamsize>(moov.size())))
        throw Error(path + ": not a whole MP4 file (its moov box is cut off)");
    }
    at += size;
  }
  if (!ftyp) throw Error(path + ": not an MP4 file (empty, or no ftyp box)");
  if (moov.empty())
    throw Error(path +
                ": not a whole MP4 file (no moov box: was it cut off while it was written?)");

  for (const Box& trak : boxes(moov, 0, moov.size(), path)) {
    if (trak.type != "trak") continue;
    auto in_trak = boxes(moov, trak.begin, trak.end, path);
    const Box* mdia = find(in_trak, "mdia");
    const Box* tkhd = find(in_trak, "tkhd");
    if (!mdia || !tkhd) continue;
    auto in_mdia = boxes(moov, mdia->begin, mdia->end, path);
    const Box* hdlr = find(in_mdia, "hdlr");
    if (!hdlr || hdlr->end - hdlr->begin < 12 ||
        std::string(reinterpret_cast<const char*>(&moov[hdlr->begin + 8]), 4) != "vide")
      continue;
    Mp4Info info;
    if (tkhd->end - tkhd->begin >= 8) {
      info.width = static_cast<int>(be(&moov[tkhd->end - 8], 4) >> 16);
      info.height = static_cast<int>(be(&moov[tkhd->end - 4], 4) >> 16);
    }
    double seconds = 0;
    if (const Box* mdhd = find(in_mdia, "mdhd")) {
      const unsigned char* p = &moov[mdhd->begin];
      const std::size_t n = mdhd->end - mdhd->begin;
      if (n >= 24 && p[0] == 0) {
        double timescale = static_cast<double>(be(p + 12, 4)),
               duration = static_cast<double>(be(p + 16, 4));
        if (timescale > 0) seconds = duration / timescale;
      } else if (n >= 36 && p[0] == 1) {
        double timescale = static_cast<double>(be(p + 20, 4)),
               duration = static_cast<double>(be(p + 24, 8));
        if (timescale > 0) seconds = duration / timescale;
      }
    }
    const Box* minf = find(in_mdia, "minf");
    if (!minf) throw Error(path + ": its video track has no sample table");
    auto in_minf = boxes(moov, minf->begin, minf->end, path);
    const Box* stbl = find(in_minf, "stbl");
    if (!stbl) throw Error(path + ": its video track has no sample table");
    auto in_stbl = boxes(moov, stbl->begin, stbl->end, path);
    if (const Box* stsz = find(in_stbl, "stsz"); stsz && stsz->end - stsz->begin >= 12)
      info.frames = static_cast<long>(be(&moov[stsz->begin + 8], 4));
    if (seconds > 0) info.fps = static_cast<double>(info.frames) / seconds;
    // stsd → the first sample entry (avc1: 78 bytes of VisualSampleEntry fields) → avcC.
    if (const Box* stsd = find(in_stbl, "stsd"); stsd && stsd->end - stsd->begin >= 16) {
      auto entries = boxes(moov, stsd->begin + 8, stsd->end, path);
      if (!entries.empty() && (entries[0].type == "avc1" || entries[0].type == "avc3") &&
          entries[0].end - entries[0].begin > 78) {
        for (const Box& b : boxes(moov, entries[0].begin + 78, entries[0].end, path))
          if (b.type == "avcC" && b.end - b.begin >= 4) {
            char hex[16];
            std::snprintf(hex, sizeof hex, "%02x%02x%02x", moov[b.begin + 1], moov[b.begin + 2],
                          moov[b.begin + 3]);
            info.codec = entries[0].type + "." + hex;
          }
      } else if (!entries.empty()) {
        info.codec = entries[0].type;
      }
    }
    return info;
  }
  throw Error(path + ": the MP4 file has no video track");
}

}  // namespace natlab::experiment
