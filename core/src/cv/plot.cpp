// OpenCV plotting shim (gait/plot.h): C++17 behind the extern "C" API.
// No exception crosses the C boundary: every entry point catches.
#include "gait/plot.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

namespace {

struct Series {
    std::vector<double> x, y;
    unsigned rgb = 0;
    int width = 1;
    gait_plot_style style = GAIT_PLOT_SOLID;
    std::string label;
};

struct Band {
    std::vector<double> x, lo, hi;
    unsigned rgb = 0;
    std::string label;
};

struct Bars {
    std::vector<double> x, y;
    double width = 1;
    unsigned rgb = 0;
    std::string label;
};

cv::Scalar bgr(unsigned rgb)
{
    return cv::Scalar(rgb & 0xff, (rgb >> 8) & 0xff, (rgb >> 16) & 0xff);
}

// "Nice" tick step (1, 2, 5 x 10^k) for about n ticks over span.
double nice_step(double span, int n)
{
    if (!(span > 0))
        return 1.0;
    double raw = span / n;
    double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double f = raw / mag;
    double s = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
    return s * mag;
}

std::string fmt(double v, double step)
{
    char buf[64];
    int dec = step >= 1 ? 0 : (int)std::ceil(-std::log10(step) - 1e-9);
    if (dec > 6)
        dec = 6;
    if (std::fabs(v) < step * 1e-9)
        v = 0;
    std::snprintf(buf, sizeof buf, "%.*f", dec, v);
    return buf;
}

} // namespace

struct gait_plot {
    int w = 0, h = 0;
    std::string title, xlabel, ylabel;
    double xlim[2] = { NAN, NAN }, ylim[2] = { NAN, NAN };
    std::vector<Series> series;
    std::vector<Band> bands;
    std::vector<Bars> bars;
    int legend_outside = 0;
    std::vector<double> xtick_at;
    std::vector<std::string> xtick_label;
};

extern "C" int gait_plot_create(gait_plot **out, int w, int h, gait_error *err)
{
    if (!out || w < 64 || h < 64 || w > 8192 || h > 8192)
        return gait_error_set(err, GAIT_EINVAL, "plot: size %d x %d outside 64..8192", w, h);
    gait_plot *p = new (std::nothrow) gait_plot;
    if (!p)
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    p->w = w;
    p->h = h;
    *out = p;
    return GAIT_OK;
}

extern "C" void gait_plot_free(gait_plot *p) { delete p; }

extern "C" void gait_plot_set_title(gait_plot *p, const char *title)
{
    if (p)
        p->title = title ? title : "";
}

extern "C" void gait_plot_set_labels(gait_plot *p, const char *xlabel, const char *ylabel)
{
    if (!p)
        return;
    p->xlabel = xlabel ? xlabel : "";
    p->ylabel = ylabel ? ylabel : "";
}

extern "C" void gait_plot_set_xlim(gait_plot *p, double lo, double hi)
{
    if (p) {
        p->xlim[0] = lo;
        p->xlim[1] = hi;
    }
}

extern "C" void gait_plot_set_ylim(gait_plot *p, double lo, double hi)
{
    if (p) {
        p->ylim[0] = lo;
        p->ylim[1] = hi;
    }
}

extern "C" int gait_plot_add_line(gait_plot *p, const double *x, const double *y, size_t n,
                                  unsigned rgb, int width, gait_plot_style style,
                                  const char *label, gait_error *err)
{
    if (!p || !x || !y || n == 0 || n > 10000000)
        return gait_error_set(err, GAIT_EINVAL, "plot: bad line series");
    try {
        Series s;
        s.x.assign(x, x + n);
        s.y.assign(y, y + n);
        s.rgb = rgb & 0xffffffu;
        s.width = width < 1 ? 1 : width > 10 ? 10 : width;
        s.style = style;
        s.label = label ? label : "";
        p->series.push_back(std::move(s));
    } catch (...) {
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    }
    return GAIT_OK;
}

extern "C" int gait_plot_add_band(gait_plot *p, const double *x, const double *lo,
                                  const double *hi, size_t n, unsigned rgb, const char *label,
                                  gait_error *err)
{
    if (!p || !x || !lo || !hi || n == 0 || n > 10000000)
        return gait_error_set(err, GAIT_EINVAL, "plot: bad band");
    try {
        Band b;
        b.x.assign(x, x + n);
        b.lo.assign(lo, lo + n);
        b.hi.assign(hi, hi + n);
        b.rgb = rgb & 0xffffffu;
        b.label = label ? label : "";
        p->bands.push_back(std::move(b));
    } catch (...) {
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    }
    return GAIT_OK;
}

extern "C" int gait_plot_add_bars(gait_plot *p, const double *x, const double *y, size_t n,
                                  double width, unsigned rgb, const char *label, gait_error *err)
{
    if (!p || !x || !y || n == 0 || n > 100000 || !(width > 0) || !std::isfinite(width))
        return gait_error_set(err, GAIT_EINVAL, "plot: bad bars");
    try {
        Bars b;
        b.x.assign(x, x + n);
        b.y.assign(y, y + n);
        b.width = width;
        b.rgb = rgb & 0xffffffu;
        b.label = label ? label : "";
        p->bars.push_back(std::move(b));
    } catch (...) {
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    }
    return GAIT_OK;
}

extern "C" void gait_plot_set_legend_outside(gait_plot *p, int outside)
{
    if (p)
        p->legend_outside = outside != 0;
}

extern "C" int gait_plot_set_xticks(gait_plot *p, const double *at, const char *const *labels,
                                    size_t n, gait_error *err)
{
    if (!p || (n && (!at || !labels)) || n > 1000)
        return gait_error_set(err, GAIT_EINVAL, "plot: bad x ticks");
    try {
        p->xtick_at.assign(at, at + n);
        p->xtick_label.clear();
        for (size_t i = 0; i < n; i++)
            p->xtick_label.emplace_back(labels[i] ? labels[i] : "");
    } catch (...) {
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    }
    return GAIT_OK;
}

namespace {

// Draw the figure into img (CV_8UC3). May throw (cv::Exception,
// std::bad_alloc): the callers catch.
int render(const gait_plot *p, cv::Mat &img, gait_error *err)
{
    // data limits
    double lim[2][2] = { { INFINITY, -INFINITY }, { INFINITY, -INFINITY } };
    auto grow = [&](double x, double y) {
        if (std::isfinite(x) && std::isfinite(y)) {
            lim[0][0] = std::fmin(lim[0][0], x);
            lim[0][1] = std::fmax(lim[0][1], x);
            lim[1][0] = std::fmin(lim[1][0], y);
            lim[1][1] = std::fmax(lim[1][1], y);
        }
    };
    for (const Series &s : p->series)
        for (size_t i = 0; i < s.x.size(); i++)
            grow(s.x[i], s.y[i]);
    for (const Band &b : p->bands)
        for (size_t i = 0; i < b.x.size(); i++)
            if (std::isfinite(b.lo[i]) && std::isfinite(b.hi[i])) {
                grow(b.x[i], b.lo[i]);
                grow(b.x[i], b.hi[i]);
            }
    for (const Bars &b : p->bars)
        for (size_t i = 0; i < b.x.size(); i++)
            if (std::isfinite(b.y[i])) {
                grow(b.x[i] - b.width / 2, 0.0);
                grow(b.x[i] + b.width / 2, b.y[i]);
            }
    const double *fix[2] = { p->xlim, p->ylim };
    for (int a = 0; a < 2; a++) {
        if (!std::isfinite(lim[a][0])) {
            lim[a][0] = 0;
            lim[a][1] = 1;
        }
        if (a == 1) { // a little air above and below the curves
            double pad = 0.05 * (lim[1][1] - lim[1][0]);
            lim[1][0] -= pad;
            lim[1][1] += pad;
        }
        if (std::isfinite(fix[a][0]))
            lim[a][0] = fix[a][0];
        if (std::isfinite(fix[a][1]))
            lim[a][1] = fix[a][1];
        if (!(lim[a][1] > lim[a][0])) {
            double c = lim[a][0];
            lim[a][0] = c - 0.5;
            lim[a][1] = c + 0.5;
        }
    }
    img.create(p->h, p->w, CV_8UC3);
    img.setTo(cv::Scalar(255, 255, 255));
    const int font = cv::FONT_HERSHEY_SIMPLEX;
    const double fs = 0.45;
    // the legend's size first: outside, it takes the right margin
    int nl = 0, lw = 0;
    auto count = [&](const std::string &label) {
        if (!label.empty()) {
            int base = 0;
            lw = std::max(lw, cv::getTextSize(label, font, fs, 1, &base).width);
            nl++;
        }
    };
    for (const Band &b : p->bands)
        count(b.label);
    for (const Bars &b : p->bars)
        count(b.label);
    for (const Series &s : p->series)
        count(s.label);
    const int left = 70, right = p->legend_outside && nl ? lw + 64 : 20;
    const int top = p->title.empty() ? 20 : 40, bottom = 55;
    cv::Rect area(left, top, p->w - left - right, p->h - top - bottom);
    if (area.width < 10 || area.height < 10)
        return gait_error_set(err, GAIT_EINVAL, "plot: figure too small");
    auto px = [&](double x) {
        return area.x + (x - lim[0][0]) / (lim[0][1] - lim[0][0]) * area.width;
    };
    auto py = [&](double y) {
        return area.y + area.height - (y - lim[1][0]) / (lim[1][1] - lim[1][0]) * area.height;
    };
    // grid and ticks (the x axis's own labels when set)
    auto xtick = [&](double v, const std::string &t) {
        int base = 0;
        cv::Size ts = cv::getTextSize(t, font, fs, 1, &base);
        int X = (int)std::lround(px(v));
        cv::line(img, { X, area.y }, { X, area.y + area.height }, cv::Scalar(230, 230, 230), 1);
        cv::line(img, { X, area.y + area.height }, { X, area.y + area.height + 5 }, cv::Scalar(0, 0, 0), 1);
        cv::putText(img, t, { X - ts.width / 2, area.y + area.height + 8 + ts.height }, font, fs,
                    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    };
    for (size_t i = 0; i < p->xtick_at.size(); i++)
        if (p->xtick_at[i] >= lim[0][0] && p->xtick_at[i] <= lim[0][1])
            xtick(p->xtick_at[i], p->xtick_label[i]);
    for (int a = p->xtick_at.empty() ? 0 : 1; a < 2; a++) {
        double step = nice_step(lim[a][1] - lim[a][0], a == 0 ? 8 : 6);
        for (double v = std::ceil(lim[a][0] / step) * step; v <= lim[a][1] + 1e-9 * step; v += step) {
            std::string t = fmt(v, step);
            int base = 0;
            cv::Size ts = cv::getTextSize(t, font, fs, 1, &base);
            if (a == 0) {
                xtick(v, t);
            } else {
                int Y = (int)std::lround(py(v));
                cv::line(img, { area.x, Y }, { area.x + area.width, Y }, cv::Scalar(230, 230, 230), 1);
                cv::line(img, { area.x - 5, Y }, { area.x, Y }, cv::Scalar(0, 0, 0), 1);
                cv::putText(img, t, { area.x - 8 - ts.width, Y + ts.height / 2 }, font, fs,
                            cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
            }
        }
    }
    cv::rectangle(img, area, cv::Scalar(0, 0, 0), 1);
    // bands beneath everything, blended at 30 %, then bars; all
    // clipped to the plot area
    cv::Mat roi = img(area);
    for (const Band &b : p->bands) {
        cv::Mat over = roi.clone();
        size_t i = 0, n = b.x.size();
        while (i < n) {
            std::vector<cv::Point> poly;
            size_t j = i;
            for (; j < n && std::isfinite(b.x[j]) && std::isfinite(b.lo[j]) && std::isfinite(b.hi[j]); j++)
                poly.emplace_back((int)std::lround(px(b.x[j]) - area.x), (int)std::lround(py(b.hi[j]) - area.y));
            for (size_t k = j; k-- > i;)
                poly.emplace_back((int)std::lround(px(b.x[k]) - area.x), (int)std::lround(py(b.lo[k]) - area.y));
            if (poly.size() >= 4)
                cv::fillPoly(over, std::vector<std::vector<cv::Point>>{ poly }, bgr(b.rgb), cv::LINE_AA);
            i = j + 1;
        }
        cv::addWeighted(over, 0.3, roi, 0.7, 0.0, roi);
    }
    for (const Bars &b : p->bars)
        for (size_t i = 0; i < b.x.size(); i++) {
            if (!std::isfinite(b.x[i]) || !std::isfinite(b.y[i]))
                continue;
            cv::Point p0((int)std::lround(px(b.x[i] - b.width / 2) - area.x), (int)std::lround(py(0.0) - area.y));
            cv::Point p1((int)std::lround(px(b.x[i] + b.width / 2) - area.x), (int)std::lround(py(b.y[i]) - area.y));
            cv::rectangle(roi, p0, p1, bgr(b.rgb), cv::FILLED);
            cv::rectangle(roi, p0, p1, cv::Scalar(60, 60, 60), 1);
        }
    // series
    for (const Series &s : p->series) {
        double dash_on = s.style == GAIT_PLOT_DASHED ? 10 : 2, dash_off = s.style == GAIT_PLOT_DASHED ? 6 : 5;
        double along = 0;
        for (size_t i = 1; i < s.x.size(); i++) {
            if (!std::isfinite(s.x[i - 1]) || !std::isfinite(s.y[i - 1]) || !std::isfinite(s.x[i]) ||
                !std::isfinite(s.y[i]))
                continue;
            cv::Point2d a(px(s.x[i - 1]) - area.x, py(s.y[i - 1]) - area.y);
            cv::Point2d b(px(s.x[i]) - area.x, py(s.y[i]) - area.y);
            if (s.style == GAIT_PLOT_SOLID) {
                cv::line(roi, a, b, bgr(s.rgb), s.width, cv::LINE_AA);
                continue;
            }
            double len = std::hypot(b.x - a.x, b.y - a.y);
            double period = dash_on + dash_off;
            for (double d = 0; d < len;) {
                double ph = std::fmod(along + d, period);
                double seg = ph < dash_on ? dash_on - ph : period - ph;
                if (seg < 1e-6) // rounding of fmod: always advance
                    seg = 1e-6;
                double e = std::fmin(len, d + seg);
                if (ph < dash_on && len > 0) {
                    cv::Point2d p0 = a + (b - a) * (d / len), p1 = a + (b - a) * (e / len);
                    cv::line(roi, p0, p1, bgr(s.rgb), s.width, cv::LINE_AA);
                }
                d = e;
            }
            along += len;
        }
    }
    // title, labels
    auto centred = [&](const std::string &t, int cx, int y, double scale) {
        int base = 0;
        cv::Size ts = cv::getTextSize(t, font, scale, 1, &base);
        cv::putText(img, t, { cx - ts.width / 2, y }, font, scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    };
    if (!p->title.empty())
        centred(p->title, area.x + area.width / 2, 26, 0.6);
    if (!p->xlabel.empty())
        centred(p->xlabel, area.x + area.width / 2, p->h - 10, 0.5);
    if (!p->ylabel.empty()) {
        int base = 0;
        cv::Size ts = cv::getTextSize(p->ylabel, font, 0.5, 1, &base);
        cv::Mat lab(ts.height + base + 4, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
        cv::putText(lab, p->ylabel, { 2, ts.height + 2 }, font, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
        cv::Mat rot;
        cv::rotate(lab, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
        int y0 = area.y + area.height / 2 - rot.rows / 2;
        if (y0 >= 0 && y0 + rot.rows <= img.rows && rot.cols + 4 < left)
            rot.copyTo(img(cv::Rect(4, y0, rot.cols, rot.rows)));
    }
    // legend: top right, inside the plot area or in the right margin
    if (nl) {
        int bx = p->legend_outside ? area.x + area.width + 6 : area.x + area.width - lw - 60;
        int by = area.y + 8;
        cv::rectangle(img, cv::Rect(bx, by, lw + 52, nl * 18 + 8), cv::Scalar(255, 255, 255), cv::FILLED);
        cv::rectangle(img, cv::Rect(bx, by, lw + 52, nl * 18 + 8), cv::Scalar(120, 120, 120), 1);
        int row = 0;
        auto swatch = [&](const std::string &label, unsigned rgb) {
            if (label.empty())
                return;
            int y = by + 14 + 18 * row++;
            cv::rectangle(img, cv::Rect(bx + 6, y - 10, 32, 11), bgr(rgb), cv::FILLED);
            cv::putText(img, label, { bx + 44, y }, font, fs, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
        };
        for (const Band &b : p->bands) {
            // the band's colour as it shows: 30 % over white
            unsigned c = 0;
            for (int sh = 0; sh < 24; sh += 8)
                c |= (unsigned)std::lround(0.3 * ((b.rgb >> sh) & 0xff) + 0.7 * 255) << sh;
            swatch(b.label, c);
        }
        for (const Bars &b : p->bars)
            swatch(b.label, b.rgb);
        for (const Series &s : p->series) {
            if (s.label.empty())
                continue;
            int y = by + 14 + 18 * row++;
            if (s.style == GAIT_PLOT_SOLID)
                cv::line(img, { bx + 6, y - 4 }, { bx + 38, y - 4 }, bgr(s.rgb), s.width, cv::LINE_AA);
            else
                for (int d = 0; d < 32; d += s.style == GAIT_PLOT_DASHED ? 12 : 6)
                    cv::line(img, { bx + 6 + d, y - 4 }, { bx + 6 + d + (s.style == GAIT_PLOT_DASHED ? 7 : 2), y - 4 },
                             bgr(s.rgb), s.width, cv::LINE_AA);
            cv::putText(img, s.label, { bx + 44, y }, font, fs, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
        }
    }
    return GAIT_OK;
}

} // namespace

extern "C" int gait_plot_save_png(const gait_plot *p, const char *path, gait_error *err)
{
    if (!p || !path)
        return gait_error_set(err, GAIT_EINVAL, "plot: NULL figure or path");
    try {
        cv::Mat img;
        int rc = render(p, img, err);
        if (rc)
            return rc;
        if (!cv::imwrite(path, img))
            return gait_error_set(err, GAIT_EIO, "plot: cannot write %s", path);
    } catch (const cv::Exception &e) {
        if (e.code == cv::Error::StsNoMem) // OpenCV's own allocator: not the file's fault
            return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
        return gait_error_set(err, GAIT_EIO, "plot: %s: %s", path, e.what());
    } catch (const std::bad_alloc &) {
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    } catch (...) {
        return gait_error_set(err, GAIT_EIO, "plot: %s: failed", path);
    }
    return GAIT_OK;
}

extern "C" int gait_plot_encode_png(const gait_plot *p, unsigned char **buf, size_t *len,
                                    gait_error *err)
{
    if (!p || !buf || !len)
        return gait_error_set(err, GAIT_EINVAL, "plot: NULL argument");
    try {
        cv::Mat img;
        int rc = render(p, img, err);
        if (rc)
            return rc;
        std::vector<unsigned char> png;
        // in memory, of an image drawn here, the encoder fails only when
        // libpng's or zlib's allocations do (OpenCV then asserts)
        bool ok = false;
        try {
            ok = cv::imencode(".png", img, png) && !png.empty();
        } catch (const cv::Exception &) {
            ok = false;
        }
        if (!ok)
            return gait_error_set(err, GAIT_ENOMEM, "plot: PNG encoding failed (out of memory)");
        unsigned char *out = static_cast<unsigned char *>(std::malloc(png.size()));
        if (!out)
            return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
        std::memcpy(out, png.data(), png.size());
        *buf = out;
        *len = png.size();
    } catch (const cv::Exception &e) {
        if (e.code == cv::Error::StsNoMem)
            return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
        return gait_error_set(err, GAIT_EIO, "plot: %s", e.what());
    } catch (const std::bad_alloc &) {
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    } catch (...) {
        return gait_error_set(err, GAIT_EIO, "plot: PNG encoding failed");
    }
    return GAIT_OK;
}
