#include "lscal/calib/session/session_writer.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "lscal/calib/session/session_reader.h"
#include "session/session_json.h"

namespace lscal {

namespace fs = std::filesystem;
using detail::JournalText;
using detail::split_journal;
using detail::to_json;

namespace {

std::string utc_now_iso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

namespace detail {

namespace {

// CRC-32 of PNG chunks (ISO 3309, reflected 0xEDB88320), slicing by 8.
struct Crc32Tables {
  uint32_t t[8][256];
  Crc32Tables() {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
      for (int k = 1; k < 8; ++k) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xff];
  }
};

uint32_t crc32_update(uint32_t crc, const unsigned char* p, size_t n) {
  static const Crc32Tables tables;
  const auto& t = tables.t;
  crc = ~crc;
  for (; n >= 8; n -= 8, p += 8) {
    const uint32_t a = crc ^ (uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24);
    crc = t[7][a & 0xff] ^ t[6][(a >> 8) & 0xff] ^ t[5][(a >> 16) & 0xff] ^ t[4][a >> 24] ^ t[3][p[4]] ^ t[2][p[5]] ^
          t[1][p[6]] ^ t[0][p[7]];
  }
  while (n-- > 0) crc = t[0][(crc ^ *p++) & 0xff] ^ (crc >> 8);
  return ~crc;
}

// Adler-32 of the zlib stream (RFC 1950), reduced every 5552 bytes as zlib does.
struct Adler32 {
  uint32_t a = 1, b = 0;
  void update(const unsigned char* p, size_t n) {
    while (n > 0) {
      const size_t k = std::min<size_t>(n, 5552);
      for (size_t i = 0; i < k; ++i) a += p[i], b += a;
      a %= 65521, b %= 65521, p += k, n -= k;
    }
  }
  uint32_t value() const { return b << 16 | a; }
};

void put_u32(std::string& out, uint32_t v) {
  const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
  out.append(bytes, 4);
}

// One PNG chunk: length, type, data, CRC over type and data.
void put_chunk(std::string& out, const char type[4], const std::string& data) {
  put_u32(out, static_cast<uint32_t>(data.size()));
  const size_t from = out.size();
  out.append(type, 4);
  out += data;
  put_u32(out, crc32_update(0, reinterpret_cast<const unsigned char*>(out.data() + from), out.size() - from));
}

// The PNG of `image` with filter None on every row and the zlib stream in stored (uncompressed)
// deflate blocks: a valid PNG that every reader decodes, at the cost of two checksums and a copy
// (~2 us per 2048-pixel line, against 13-60 us for libpng at level 1, which tries every filter and
// deflates) — what a scan streaming thousands of lines a second needs.
std::string encode_png_stored(const cv::Mat& image) {
  const bool sixteen = image.depth() == CV_16U;
  const size_t row_bytes = static_cast<size_t>(image.cols) * (sixteen ? 2 : 1);
  const size_t raw = (row_bytes + 1) * static_cast<size_t>(image.rows);  // a filter byte per row
  constexpr size_t kBlock = 65535;                                        // the most a stored block holds
  std::string idat;
  idat.reserve(2 + raw + 5 * (raw / kBlock + 1) + 4);
  idat += '\x78', idat += '\x01';  // zlib header: deflate, 32 KiB window, no dictionary, fastest (0x7801 % 31 == 0)
  Adler32 adler;
  std::string row(row_bytes + 1, '\0');
  size_t in_block = 0, block_start = 0;
  auto open_block = [&](size_t remaining) {
    const size_t len = std::min(remaining, kBlock);
    const bool last = remaining <= kBlock;
    idat += static_cast<char>(last ? 1 : 0);
    idat += static_cast<char>(len & 0xff), idat += static_cast<char>(len >> 8);
    idat += static_cast<char>(~len & 0xff), idat += static_cast<char>((~len >> 8) & 0xff);
    block_start = len;
    in_block = 0;
  };
  size_t remaining = raw;
  open_block(remaining);
  for (int r = 0; r < image.rows; ++r) {
    const unsigned char* src = image.ptr<unsigned char>(r);
    if (sixteen) {  // PNG samples are big-endian
      for (size_t i = 0; i < row_bytes; i += 2) row[1 + i] = static_cast<char>(src[i + 1]), row[2 + i] = static_cast<char>(src[i]);
    } else {
      std::memcpy(row.data() + 1, src, row_bytes);
    }
    adler.update(reinterpret_cast<const unsigned char*>(row.data()), row.size());
    size_t done = 0;
    while (done < row.size()) {
      if (in_block == block_start) open_block(remaining);
      const size_t n = std::min(row.size() - done, block_start - in_block);
      idat.append(row, done, n);
      done += n, in_block += n, remaining -= n;
    }
  }
  put_u32(idat, adler.value());
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32(ihdr, static_cast<uint32_t>(image.cols));
  put_u32(ihdr, static_cast<uint32_t>(image.rows));
  ihdr += static_cast<char>(sixteen ? 16 : 8);  // bit depth
  ihdr += '\0', ihdr += '\0', ihdr += '\0', ihdr += '\0';  // grey, deflate, adaptive filtering, no interlace
  out.reserve(idat.size() + 64);
  put_chunk(out, "IHDR", ihdr);
  put_chunk(out, "IDAT", idat);
  put_chunk(out, "IEND", "");
  return out;
}

}  // namespace

Expected<std::string> encode_png(const cv::Mat& image, const std::string& what, int compression) {
  if (image.empty() || image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U))
    return Error(ErrorCode::kInvalidArgument, what + ": must be a non-empty single-channel 8 or 16 bit image");
  if (compression == 0) return encode_png_stored(image);
  std::vector<uchar> buf;
  try {
    if (!cv::imencode(".png", image, buf, {cv::IMWRITE_PNG_COMPRESSION, compression}))
      return Error(ErrorCode::kInternal, what + ": PNG encoding failed");
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kInternal, what + ": PNG encoding failed: " + e.what());
  }
  return std::string(buf.begin(), buf.end());
}

Status append_journal_line(const fs::path& journal, const std::string& line) {
  // Commit: one write() of the whole line, then fdatasync. A crash before the '\n' is durable
  // leaves a torn line that readers ignore.
  const int fd = ::open(journal.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) return errno_error(journal, "cannot open the journal for appending");
  struct stat before{};
  const bool sized = ::fstat(fd, &before) == 0;
  Status s = write_all(fd, line, journal);
  if (s && ::fdatasync(fd) != 0) s = errno_error(journal, "fdatasync failed");
  if (!s && sized) {
    // A short write (ENOSPC) would leave a line without its '\n', and the next line would be
    // glued to it: cut it off.
    if (::ftruncate(fd, before.st_size) == 0) (void)::fdatasync(fd);
  }
  if (::close(fd) != 0 && s) s = errno_error(journal, "close failed");
  return s;
}

Status create_directory_atomically(const fs::path& directory, const std::function<Status(const fs::path&)>& fill) {
  std::error_code ec;
  const fs::path parent = directory.has_parent_path() ? directory.parent_path() : fs::path(".");
  const fs::path staging = parent / ("." + directory.filename().string() + ".creating." + std::to_string(::getpid()));
  fs::remove_all(staging, ec);
  if (!fs::create_directories(staging, ec))
    return Error(error_code_of_errno(ec.value()), staging.string() + ": cannot create directory: " + ec.message());
  Status s = fill(staging);
  if (s && ::rename(staging.c_str(), directory.c_str()) != 0) s = errno_error(directory, "cannot rename the new directory into place");
  if (s) s = fsync_directory(parent);
  if (!s) fs::remove_all(staging, ec);
  return s;
}

}  // namespace detail

Expected<SessionWriter> SessionWriter::create(const fs::path& directory, SessionManifest manifest, const RigFile& rig,
                                              const Pattern& pattern) {
  if (Status s = rig.check(); !s) return s.error().with_context("rig");
  if (Status s = pattern.check(); !s) return s.error().with_context("pattern");
  std::error_code ec;
  if (fs::exists(directory, ec))
    return Error(ErrorCode::kInvalidArgument, directory.string() + ": already exists; a new session needs a new directory "
                                                                   "(use resume to append to an existing one)");
  if (manifest.software_version.empty()) manifest.software_version = software_version();
  if (manifest.created_utc.empty()) manifest.created_utc = utc_now_iso8601();
  if (manifest.rig_id.empty()) manifest.rig_id = rig.rig_id;
  manifest.format_version = kSessionFormatVersion;
  for (const auto& [name, field] : {std::pair{manifest.rig_file, "rig_file"}, std::pair{manifest.pattern_file, "pattern_file"},
                                    std::pair{manifest.journal_file, "journal_file"}}) {
    if (Status s = check_relative_file_name(name, std::string("manifest.") + field); !s) return s.error();
  }

  // Build the directory under a temporary name so that it appears complete or not at all.
  Status s = detail::create_directory_atomically(directory, [&](const fs::path& staging) -> Status {
    fs::create_directories(staging / "poses", ec);
    auto put = [&](const std::string& name, const std::string& bytes) -> Status {
      const fs::path p = staging / name;
      if (p.has_parent_path() && !fs::exists(p.parent_path(), ec)) fs::create_directories(p.parent_path(), ec);
      return write_file_atomically(p, bytes);
    };
    Status st = put(manifest.rig_file, rig_to_yaml(rig));
    if (st) st = put(manifest.pattern_file, pattern_to_yaml(pattern));
    if (st) st = put(manifest.journal_file, "");
    if (st) st = put(kSessionManifestFile, to_json(manifest).dump(2) + "\n");
    return st;
  });
  if (!s) return s.error();
  SessionWriter w;
  w.directory_ = directory;
  w.manifest_ = manifest;
  w.rig_ = rig;
  return w;
}

Expected<SessionWriter> SessionWriter::resume(const fs::path& directory) {
  auto session = load_session(directory, SessionLoadOptions{.check_images = false});
  if (!session) return session.error();
  const fs::path journal_path = session->path_of(session->manifest.journal_file);
  auto text = read_file(journal_path);
  if (!text) return text.error();
  const JournalText journal = split_journal(*text);
  if (journal.torn_tail) {
    // Cut the torn line so the next append starts on a fresh line.
    if (::truncate(journal_path.c_str(), static_cast<off_t>(journal.complete_bytes)) != 0)
      return errno_error(journal_path, "cannot drop the incomplete last journal line");
  }
  // Whatever an add_pose() that never committed left in poses/ (temporaries, or images without a
  // journal line) is not part of the session: remove it, so the next pose starts clean.
  std::set<fs::path> referenced;
  for (const auto& p : session->poses) {
    referenced.insert(session->path_of(p.frame_image).lexically_normal());
    referenced.insert(session->path_of(p.line_image).lexically_normal());
  }
  std::error_code ec;
  for (fs::directory_iterator it(directory / "poses", ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec) && !referenced.count(it->path().lexically_normal())) fs::remove(it->path(), ec);

  for (fs::directory_iterator it(directory / "scans", ec), end; !ec && it != end; it.increment(ec))
    if (it->path().filename().string().starts_with(".")) fs::remove_all(it->path(), ec);

  SessionWriter w;
  w.directory_ = directory;
  w.manifest_ = session->manifest;
  w.rig_ = session->rig;
  for (const auto& p : session->poses) w.pose_ids_.push_back(p.id);
  return w;
}

Status SessionWriter::add_pose(PoseRecord record, const cv::Mat& frame_image, const cv::Mat& line_image) {
  if (Status s = check_pose_id(record.id, "pose id"); !s) return s;
  for (const auto& id : pose_ids_)
    if (id == record.id)
      return Error(ErrorCode::kInvalidArgument, "pose id '" + record.id + "' is already in session " + directory_.string());
  if (frame_image.cols != rig_.frame_camera.width || frame_image.rows != rig_.frame_camera.height)
    return Error(ErrorCode::kInvalidArgument, "pose '" + record.id + "': frame image is " + std::to_string(frame_image.cols) +
                                                  " x " + std::to_string(frame_image.rows) + ", the rig's frame camera " +
                                                  std::to_string(rig_.frame_camera.width) + " x " +
                                                  std::to_string(rig_.frame_camera.height));
  if (line_image.cols != rig_.line_sensor_pixels)
    return Error(ErrorCode::kInvalidArgument, "pose '" + record.id + "': line-scan capture is " +
                                                  std::to_string(line_image.cols) + " pixels wide, the rig's sensor " +
                                                  std::to_string(rig_.line_sensor_pixels));
  record.frame_image = "poses/" + record.id + ".frame.png";
  record.line_image = "poses/" + record.id + ".line.png";
  auto frame_png = detail::encode_png(frame_image, "pose '" + record.id + "' frame image");
  if (!frame_png) return frame_png.error();
  auto line_png = detail::encode_png(line_image, "pose '" + record.id + "' line-scan capture");
  if (!line_png) return line_png.error();
  std::error_code ec;
  fs::create_directories(directory_ / "poses", ec);
  // A failed add_pose (disk full, I/O error) leaves no part of the pose behind: the images it
  // stored are removed and the journal is cut back to its previous length, so the session looks
  // exactly as before and the next pose can take the same id.
  const auto drop_images = [&] {
    ::unlink((directory_ / record.frame_image).c_str());
    ::unlink((directory_ / record.line_image).c_str());
  };
  if (Status s = write_file_atomically(directory_ / record.frame_image, *frame_png); !s) return s;
  if (Status s = write_file_atomically(directory_ / record.line_image, *line_png); !s) {
    drop_images();
    return s;
  }

  if (Status s = detail::append_journal_line(directory_ / manifest_.journal_file, to_json(record).dump() + "\n"); !s) {
    drop_images();
    return s;
  }
  pose_ids_.push_back(record.id);
  return Status::ok();
}

Expected<ScanWriter> SessionWriter::begin_scan(const std::string& id, const ScanDirectory& description) {
  if (Status s = check_pose_id(id, "scan id"); !s) return s.error();
  if (description.sensor_pixels != rig_.line_sensor_pixels)
    return Error(ErrorCode::kInvalidArgument, "scan '" + id + "': " + std::to_string(description.sensor_pixels) +
                                                  " sensor pixels, the rig's line camera " + std::to_string(rig_.line_sensor_pixels));
  std::error_code ec;
  fs::create_directories(directory_ / "scans", ec);
  if (ec) return Error(error_code_of_errno(ec.value()), (directory_ / "scans").string() + ": cannot create directory: " + ec.message());
  return ScanWriter::create(directory_ / "scans" / id, description);
}

}  // namespace lscal
