// GigE Vision line-scan camera through Aravis 0.8 (private to acquire/; built through factory.h).
//
// Opened by IP address (unicast only) or by Aravis device id (which makes Aravis run discovery,
// a broadcast: only on the camera's own network or in a private namespace). A receive thread
// pops buffers from the Aravis stream, turns each into a Capture (copying the pixels into a
// recycled image of an ImagePool, so the Aravis buffer goes straight back to the stream and a
// consumer may keep captures as long as it likes) and delivers it. While streaming, a camera that
// stops answering or no longer grants this host control is reported through
// CameraDevice::report_control_lost (the receive thread's watchdog; see receive_loop).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "lscal/acquire/factory.h"
#include "lscal/acquire/line_scan_camera_device.h"

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvStream ArvStream;
typedef struct _ArvBuffer ArvBuffer;

namespace lscal::acquire {

class ImagePool;

class AravisLineScanCamera final : public LineScanCameraDevice {
 public:
  // `companion` is kept alive as long as the device (the simulated camera it talks to, if any).
  static Expected<std::unique_ptr<LineScanCameraDevice>> create(const BackendSpec& spec,
                                                                std::shared_ptr<void> companion);
  ~AravisLineScanCamera() override;

 protected:
  Status do_open() override;
  Status do_configure(const LineScanConfig& config) override;
  Status do_start() override;
  Status do_stop() override;
  Status do_close() override;
  Status do_software_trigger() override;
  TransportStats do_transport_stats() const override;

 private:
  AravisLineScanCamera(std::string name, std::string device);
  void receive_loop();
  Capture to_capture(ArvBuffer* buffer);
  uint64_t unwrap_frame_id(uint64_t id, bool failed);
  void update_transport_stats();  // receive thread
  static void on_stream_event(void* self, int type, ArvBuffer* buffer);

  const std::string device_;  // address or id
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  LineScanConfig config_;
  size_t payload_ = 0;
  std::atomic<bool> receiving_{false};
  std::thread receiver_;
  bool have_frame_id_ = false;
  uint64_t last_frame_id_ = 0;
  uint64_t frame_id_base_ = 0;
  int64_t watchdog_ns_ = 1000000000;  // no buffer for this long: probe the camera
  // Receive thread only: the stream's infos (ids looked up at start) and the last delivered sequence.
  int info_missing_frames_ = -1, info_missing_packets_ = -1, info_resend_requests_ = -1,
      info_resent_packets_ = -1, info_received_packets_ = -1;
  bool have_sequence_ = false;
  uint64_t last_sequence_ = 0;
  uint64_t underruns_explained_ = 0;     // by a gap already delivered
  unsigned stream_port_ = 0;              // the stream socket's local UDP port
  uint64_t socket_drops_explained_ = 0, socket_drops_at_start_ = 0;
  mutable std::mutex transport_mutex_;  // guards transport_
  TransportStats transport_;            // snapshot, updated by the receive thread after each buffer
  std::unique_ptr<ImagePool> images_;  // made by do_start for the configured geometry
  std::shared_ptr<void> companion_;   // destroyed after close() in the destructor
};

}  // namespace lscal::acquire
