#include "output/video_writer.h"

#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace tvcast {

namespace {

const char* encoderName(const VideoSpec& spec) { return spec.container == "mp4" ? "libx264" : "libvpx-vp9"; }

std::string avError(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

}  // namespace

struct VideoWriter::Impl {
  std::filesystem::path path;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  int width = 0, height = 0;           // the frames'
  int codedWidth = 0, codedHeight = 0;  // even for yuv420p
  long long pts_ms = 0;
  std::map<long long, long long> durations;  // pts -> duration (ms), for the packets
  std::vector<unsigned char> padded;
  bool finished = false;

  [[noreturn]] void fail(const std::string& what, int code = 0) const {
    throw std::runtime_error(path.string() + ": " + what + (code ? " (" + avError(code) + ")" : ""));
  }

  void open(const VideoSpec& spec);
  void drain(bool flushing);

  ~Impl() {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
    }
  }
};

void VideoWriter::Impl::open(const VideoSpec& spec) {
  av_log_set_level(AV_LOG_ERROR);  // not the encoders' statistics
  int rc = avformat_alloc_output_context2(&format, nullptr, spec.container.c_str(), path.c_str());
  if (rc < 0 || !format) fail("cannot make a " + spec.container + " file", rc);
  const AVCodec* encoder = avcodec_find_encoder_by_name(encoderName(spec));
  if (!encoder) fail(std::string("FFmpeg has no ") + encoderName(spec) + " encoder");
  stream = avformat_new_stream(format, nullptr);
  codec = avcodec_alloc_context3(encoder);
  frame = av_frame_alloc();
  packet = av_packet_alloc();
  if (!stream || !codec || !frame || !packet) fail("out of memory");
  codedWidth = spec.chroma444 ? width : (width + 1) / 2 * 2;
  codedHeight = spec.chroma444 ? height : (height + 1) / 2 * 2;
  codec->width = codedWidth;
  codec->height = codedHeight;
  codec->pix_fmt = spec.chroma444 ? AV_PIX_FMT_YUV444P : AV_PIX_FMT_YUV420P;
  codec->time_base = AVRational{1, 1000};  // milliseconds
  codec->framerate = AVRational{spec.fps, 1};
  codec->gop_size = 4 * spec.fps;
  codec->color_range = AVCOL_RANGE_MPEG;
  codec->colorspace = AVCOL_SPC_BT709;
  codec->color_primaries = AVCOL_PRI_BT709;
  codec->color_trc = AVCOL_TRC_IEC61966_2_1;  // the frames are sRGB
  if (format->oformat->flags & AVFMT_GLOBALHEADER) codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  const std::string crf = std::to_string(spec.crf.value_or(spec.container == "mp4" ? 18 : 24));
  av_opt_set(codec->priv_data, "crf", crf.c_str(), 0);
  if (spec.container == "mp4") {
    av_opt_set(codec->priv_data, "preset", "medium", 0);
    if (spec.chroma444) av_opt_set(codec->priv_data, "profile", "high444", 0);
  } else {
    codec->bit_rate = 0;  // constant quality
    av_opt_set(codec->priv_data, "deadline", "good", 0);
    av_opt_set(codec->priv_data, "cpu-used", "4", 0);
    av_opt_set(codec->priv_data, "row-mt", "1", 0);
  }
  codec->thread_count = 1;  // the same bytes on every machine
  if ((rc = avcodec_open2(codec, encoder, nullptr)) < 0) fail(std::string("cannot open the ") + encoderName(spec) + " encoder", rc);
  if ((rc = avcodec_parameters_from_context(stream->codecpar, codec)) < 0) fail("cannot set the stream's parameters", rc);
  stream->time_base = codec->time_base;
  if ((rc = avio_open(&format->pb, path.c_str(), AVIO_FLAG_WRITE)) < 0) fail("cannot open for writing", rc);
  if ((rc = avformat_write_header(format, nullptr)) < 0) fail("cannot write the header", rc);
  frame->format = codec->pix_fmt;
  frame->width = codedWidth;
  frame->height = codedHeight;
  if ((rc = av_frame_get_buffer(frame, 0)) < 0) fail("cannot allocate a frame", rc);
  sws = sws_getContext(codedWidth, codedHeight, AV_PIX_FMT_RGB24, codedWidth, codedHeight, codec->pix_fmt,
                       SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INT, nullptr, nullptr, nullptr);
  if (!sws) fail("cannot make the RGB to YUV conversion");
  const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
  sws_setColorspaceDetails(sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);  // full-range RGB to limited-range BT.709
}

void VideoWriter::Impl::drain(bool flushing) {
  while (true) {
    const int rc = avcodec_receive_packet(codec, packet);
    if (rc == AVERROR(EAGAIN) || (flushing && rc == AVERROR_EOF)) return;
    if (rc < 0) fail("cannot encode a frame", rc);
    if (const auto it = durations.find(packet->pts); it != durations.end()) packet->duration = it->second;
    av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
    packet->stream_index = stream->index;
    const int w = av_interleaved_write_frame(format, packet);
    if (w < 0) fail("cannot write a frame", w);
  }
}

VideoWriter::VideoWriter(const std::filesystem::path& path, const VideoSpec& spec, int width, int height)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->width = width;
  impl_->height = height;
  impl_->open(spec);
}

VideoWriter::~VideoWriter() = default;

void VideoWriter::add(const std::vector<unsigned char>& rgb, long long duration_ms) {
  Impl& v = *impl_;
  const unsigned char* src = rgb.data();
  if (v.codedWidth != v.width || v.codedHeight != v.height) {  // repeat the last column and row
    v.padded.resize(std::size_t(v.codedWidth) * std::size_t(v.codedHeight) * 3);
    for (int y = 0; y < v.codedHeight; ++y)
      for (int x = 0; x < v.codedWidth; ++x)
        std::memcpy(&v.padded[(std::size_t(y) * std::size_t(v.codedWidth) + std::size_t(x)) * 3],
                    &rgb[(std::size_t(std::min(y, v.height - 1)) * std::size_t(v.width) + std::size_t(std::min(x, v.width - 1))) * 3], 3);
    src = v.padded.data();
  }
  int rc = av_frame_make_writable(v.frame);
  if (rc < 0) v.fail("cannot write into a frame", rc);
  const int stride = 3 * v.codedWidth;
  sws_scale(v.sws, &src, &stride, 0, v.codedHeight, v.frame->data, v.frame->linesize);
  v.frame->pts = v.pts_ms;
  v.durations[v.pts_ms] = duration_ms;
  v.pts_ms += std::max(duration_ms, 1LL);
  if ((rc = avcodec_send_frame(v.codec, v.frame)) < 0) v.fail("cannot encode a frame", rc);
  v.drain(false);
}

void VideoWriter::finish() {
  Impl& v = *impl_;
  if (v.finished) return;
  const int rc = avcodec_send_frame(v.codec, nullptr);
  if (rc < 0) v.fail("cannot flush the encoder", rc);
  v.drain(true);
  const int t = av_write_trailer(v.format);
  if (t < 0) v.fail("cannot write the trailer", t);
  avio_closep(&v.format->pb);
  v.finished = true;
}

std::string VideoWriter::problem(const VideoSpec& spec) {
  if (!avcodec_find_encoder_by_name(encoderName(spec)))
    return std::string("FFmpeg's libraries here have no ") + encoderName(spec) + " encoder for " + spec.container;
  return "";
}

std::vector<long long> VideoWriter::frameDurations_ms(const VideoSpec& spec, const std::vector<double>& durations_s) {
  const std::size_t n = durations_s.size();
  std::vector<long long> out(n, std::max(1LL, std::llround(1000.0 / spec.fps)));
  if (!spec.timeTrue || n == 0) return out;
  double total = 0;
  for (double d : durations_s) total += d;
  const double length_ms = 1000.0 * (spec.length_s > 0 ? spec.length_s : double(n) / spec.fps);
  // Each frame's end rounded on the running sum, so that the frames add up to the length to the
  // millisecond; every frame at least 1 ms (taken from its neighbours).
  const long long length = std::max(std::llround(length_ms), (long long)n);
  std::vector<long long> end(n);
  double sum = 0;
  for (std::size_t f = 0; f < n; ++f) {
    sum += durations_s[f];
    end[f] = std::max(std::llround(double(length) * sum / total), f > 0 ? end[f - 1] + 1 : 1LL);
  }
  end[n - 1] = length;
  for (std::size_t f = n - 1; f-- > 0;) end[f] = std::min(end[f], end[f + 1] - 1);
  for (std::size_t f = 0; f < n; ++f) out[f] = end[f] - (f > 0 ? end[f - 1] : 0);
  return out;
}

}  // namespace tvcast
