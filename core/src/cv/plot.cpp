// OpenCV plotting shim (gait/plot.h): C++17 behind the extern "C" API.
// No exception crosses the C boundary: every entry point catches.
#include "gait/plot.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

extern "C" int gait_plot_save_png(const gait_plot *p, const char *path, gait_error *err)
{
    if (!p || !path)
        return gait_error_set(err, GAIT_EINVAL, "plot: NULL figure or path");
    try {
        // data limits
        double lim[2][2] = { { INFINITY, -INFINITY }, { INFINITY, -INFINITY } };
        for (const Series &s : p->series)
            for (size_t i = 0; i < s.x.size(); i++)
                if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
                    lim[0][0] = std::fmin(lim[0][0], s.x[i]);
                    lim[0][1] = std::fmax(lim[0][1], s.x[i]);
                    lim[1][0] = std::fmin(lim[1][0], s.y[i]);
                    lim[1][1] = std::fmax(lim[1][1], s.y[i]);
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
        cv::Mat img(p->h, p->w, CV_8UC3, cv::Scalar(255, 255, 255));
        const int font = cv::FONT_HERSHEY_SIMPLEX;
        const double fs = 0.45;
        const int left = 70, right = 20, top = p->title.empty() ? 20 : 40, bottom = 55;
        cv::Rect area(left, top, p->w - left - right, p->h - top - bottom);
        if (area.width < 10 || area.height < 10)
            return gait_error_set(err, GAIT_EINVAL, "plot: figure too small");
        auto px = [&](double x) {
            return area.x + (x - lim[0][0]) / (lim[0][1] - lim[0][0]) * area.width;
        };
        auto py = [&](double y) {
            return area.y + area.height - (y - lim[1][0]) / (lim[1][1] - lim[1][0]) * area.height;
        };
        // grid and ticks
        for (int a = 0; a < 2; a++) {
            double step = nice_step(lim[a][1] - lim[a][0], a == 0 ? 8 : 6);
            for (double v = std::ceil(lim[a][0] / step) * step; v <= lim[a][1] + 1e-9 * step; v += step) {
                std::string t = fmt(v, step);
                int base = 0;
                cv::Size ts = cv::getTextSize(t, font, fs, 1, &base);
                if (a == 0) {
                    int X = (int)std::lround(px(v));
                    cv::line(img, { X, area.y }, { X, area.y + area.height }, cv::Scalar(230, 230, 230), 1);
                    cv::line(img, { X, area.y + area.height }, { X, area.y + area.height + 5 }, cv::Scalar(0, 0, 0), 1);
                    cv::putText(img, t, { X - ts.width / 2, area.y + area.height + 8 + ts.height }, font, fs,
                                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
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
        // series, clipped to the plot area
        cv::Mat roi = img(area);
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
        // legend, top right inside the plot area
        int nl = 0, lw = 0;
        for (const Series &s : p->series)
            if (!s.label.empty()) {
                int base = 0;
                lw = std::max(lw, cv::getTextSize(s.label, font, fs, 1, &base).width);
                nl++;
            }
        if (nl) {
            int bx = area.x + area.width - lw - 60, by = area.y + 8;
            cv::rectangle(img, cv::Rect(bx, by, lw + 52, nl * 18 + 8), cv::Scalar(255, 255, 255), cv::FILLED);
            cv::rectangle(img, cv::Rect(bx, by, lw + 52, nl * 18 + 8), cv::Scalar(120, 120, 120), 1);
            int row = 0;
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
        if (!cv::imwrite(path, img))
            return gait_error_set(err, GAIT_EIO, "plot: cannot write %s", path);
    } catch (const cv::Exception &e) {
        return gait_error_set(err, GAIT_EIO, "plot: %s: %s", path, e.what());
    } catch (const std::bad_alloc &) {
        return gait_error_set(err, GAIT_ENOMEM, "plot: out of memory");
    } catch (...) {
        return gait_error_set(err, GAIT_EIO, "plot: %s: failed", path);
    }
    return GAIT_OK;
}
