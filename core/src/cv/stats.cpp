// OpenCV statistics shim (gait/cvstats.h): PCA, symmetric eigen, LDA and the
// peer matchers of the benchmarks. C++ stays in this file; no exception
// crosses the extern "C" boundary.
#include "gait/cvstats.h"

#include <opencv2/core.hpp>
#include <opencv2/core/core_c.h>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>

#include <algorithm>
#include <cstring>
#include <new>
#include <vector>

namespace {

int from_exception(gait_error *err, const char *what, const cv::Exception &e)
{
    int code = (e.code == cv::Error::StsNoMem) ? GAIT_ENOMEM : GAIT_ESINGULAR;
    return gait_error_set(err, code, "%s: OpenCV: %s", what, e.what());
}

} // namespace

extern "C" int gait_cv_pca(const double *X, size_t n, size_t d, size_t k_max, double retain,
                           double *mean, double *basis, double *eigval, size_t *k_out,
                           gait_error *err)
{
    if (!X || !mean || !basis || !eigval || !k_out || n < 2 || d < 1 || k_max < 1 ||
        k_max > std::min(n, d) || !(retain > 0.0 && retain <= 1.0))
        return gait_error_set(err, GAIT_EINVAL, "gait_cv_pca: bad arguments (n %zu, d %zu, k %zu)",
                              n, d, k_max);
    try {
        cv::Mat data((int)n, (int)d, CV_64F, const_cast<double *>(X));
        // All components first (k_max), then the variance rule picks k.
        cv::PCA pca(data, cv::noArray(), cv::PCA::DATA_AS_ROW, (int)k_max);
        const cv::Mat &ev = pca.eigenvalues;  // k x 1, descending
        const cv::Mat &vec = pca.eigenvectors; // k x d
        // The total variance is the trace of the covariance, not only the
        // kept eigenvalues: sum of squared deviations / n (cv::PCA's scale).
        double total = 0.0;
        for (size_t i = 0; i < n; i++)
            for (size_t j = 0; j < d; j++) {
                double dv = X[i * d + j] - pca.mean.at<double>(0, (int)j);
                total += dv * dv;
            }
        total /= (double)n;
        size_t kk = (size_t)ev.rows;
        if (kk > k_max)
            kk = k_max;
        size_t k = kk;
        double acc = 0.0;
        for (size_t i = 0; i < kk; i++) {
            acc += ev.at<double>((int)i, 0);
            if (total > 0.0 && acc >= retain * total) {
                k = i + 1;
                break;
            }
        }
        for (size_t j = 0; j < d; j++)
            mean[j] = pca.mean.at<double>(0, (int)j);
        for (size_t i = 0; i < kk; i++) {
            eigval[i] = ev.at<double>((int)i, 0);
            for (size_t j = 0; j < d; j++)
                basis[i * d + j] = vec.at<double>((int)i, (int)j);
        }
        for (size_t i = kk; i < k_max; i++) {
            eigval[i] = 0.0;
            for (size_t j = 0; j < d; j++)
                basis[i * d + j] = 0.0;
        }
        *k_out = k;
    } catch (const cv::Exception &e) {
        return from_exception(err, "gait_cv_pca", e);
    } catch (const std::bad_alloc &) {
        return gait_error_set(err, GAIT_ENOMEM, "gait_cv_pca: out of memory");
    }
    return GAIT_OK;
}

extern "C" int gait_cv_eigen_sym(const double *A, size_t n, double *eigval, double *eigvec,
                                 gait_error *err)
{
    if (!A || !eigval || !eigvec || n < 1)
        return gait_error_set(err, GAIT_EINVAL, "gait_cv_eigen_sym: bad arguments");
    try {
        cv::Mat a((int)n, (int)n, CV_64F, const_cast<double *>(A));
        cv::Mat sym = (a + a.t()) * 0.5; // cv::eigen reads one triangle; make both agree
        cv::Mat ev, vec;
        if (!cv::eigen(sym, ev, vec))
            return gait_error_set(err, GAIT_ESINGULAR, "gait_cv_eigen_sym: no convergence");
        for (size_t i = 0; i < n; i++) {
            eigval[i] = ev.at<double>((int)i, 0);
            for (size_t j = 0; j < n; j++)
                eigvec[i * n + j] = vec.at<double>((int)i, (int)j);
        }
    } catch (const cv::Exception &e) {
        return from_exception(err, "gait_cv_eigen_sym", e);
    } catch (const std::bad_alloc &) {
        return gait_error_set(err, GAIT_ENOMEM, "gait_cv_eigen_sym: out of memory");
    }
    return GAIT_OK;
}

extern "C" int gait_cv_lda(const double *X, const int *labels, size_t n, size_t d, size_t k,
                           double *W, double *eigval, gait_error *err)
{
    if (!X || !labels || !W || !eigval || n < 2 || d < 1 || k < 1 || k > d)
        return gait_error_set(err, GAIT_EINVAL, "gait_cv_lda: bad arguments");
    try {
        cv::Mat data((int)n, (int)d, CV_64F, const_cast<double *>(X));
        cv::Mat lab((int)n, 1, CV_32S, const_cast<int *>(labels));
        cv::LDA lda(data, lab, (int)k);
        cv::Mat ev = lda.eigenvalues();   // 1 x k (or k x 1), may be complex-stripped real
        cv::Mat vec = lda.eigenvectors(); // d x k
        cv::Mat ev64, vec64;
        ev.convertTo(ev64, CV_64F);
        vec.convertTo(vec64, CV_64F);
        if ((size_t)vec64.cols < k || (size_t)vec64.rows != d)
            return gait_error_set(err, GAIT_ESINGULAR, "gait_cv_lda: %d components for %zu asked",
                                  vec64.cols, k);
        cv::Mat evf = ev64.reshape(1, (int)ev64.total());
        for (size_t i = 0; i < k; i++) {
            eigval[i] = evf.at<double>((int)i, 0);
            for (size_t j = 0; j < d; j++)
                W[i * d + j] = vec64.at<double>((int)j, (int)i);
        }
    } catch (const cv::Exception &e) {
        return from_exception(err, "gait_cv_lda", e);
    } catch (const std::bad_alloc &) {
        return gait_error_set(err, GAIT_ENOMEM, "gait_cv_lda: out of memory");
    }
    return GAIT_OK;
}

// BFMatcher indexes train rows with 18 bits per image (IMGIDX_ONE): the
// rows are added as several images of at most CHUNK rows each.
static const size_t CHUNK = 1u << 17;

struct gait_cv_matcher {
    cv::Ptr<cv::DescriptorMatcher> m;
    size_t d;
    size_t chunk;
    std::vector<std::vector<cv::DMatch>> res; // reused between queries
};

extern "C" int gait_cv_matcher_setup(gait_cv_matcher **out, gait_cv_matcher_kind kind,
                                     const float *data, size_t n, size_t d, size_t stride,
                                     gait_error *err)
{
    if (!out || !data || n < 1 || d < 1 || stride < d || n > (size_t)INT32_MAX)
        return gait_error_set(err, GAIT_EINVAL, "gait_cv_matcher_setup: bad arguments");
    gait_cv_matcher *gm = nullptr;
    try {
        gm = new gait_cv_matcher();
        gm->d = d;
        cv::Mat rows((int)n, (int)d, CV_32F, const_cast<float *>(data), stride * sizeof(float));
        if (kind == GAIT_CV_BF_L2)
            gm->m = cv::makePtr<cv::BFMatcher>(cv::NORM_L2, false);
        else if (kind == GAIT_CV_FLANN)
            gm->m = cv::makePtr<cv::FlannBasedMatcher>();
        else {
            delete gm;
            return gait_error_set(err, GAIT_EINVAL, "gait_cv_matcher_setup: kind %d", (int)kind);
        }
        std::vector<cv::Mat> imgs;
        gm->chunk = (kind == GAIT_CV_BF_L2) ? CHUNK : n;
        for (size_t r0 = 0; r0 < n; r0 += gm->chunk) {
            size_t r1 = std::min(n, r0 + gm->chunk);
            imgs.push_back(rows.rowRange((int)r0, (int)r1).clone());
        }
        gm->m->add(imgs);
        gm->m->train();
    } catch (const cv::Exception &e) {
        delete gm;
        return from_exception(err, "gait_cv_matcher_setup", e);
    } catch (const std::bad_alloc &) {
        delete gm;
        return gait_error_set(err, GAIT_ENOMEM, "gait_cv_matcher_setup: out of memory");
    }
    *out = gm;
    return GAIT_OK;
}

extern "C" int gait_cv_matcher_knn(gait_cv_matcher *m, const float *query, size_t k, int *idx,
                                   float *dist, size_t *n_out, gait_error *err)
{
    if (!m || !query || !idx || !dist || !n_out || k < 1)
        return gait_error_set(err, GAIT_EINVAL, "gait_cv_matcher_knn: bad arguments");
    try {
        cv::Mat q(1, (int)m->d, CV_32F, const_cast<float *>(query));
        m->m->knnMatch(q, m->res, (int)k);
        size_t got = m->res.empty() ? 0 : m->res[0].size();
        if (got > k) // FLANN may hand back more than asked: never write past k
            got = k;
        for (size_t i = 0; i < got; i++) {
            idx[i] = (int)((size_t)m->res[0][i].imgIdx * m->chunk + (size_t)m->res[0][i].trainIdx);
            dist[i] = m->res[0][i].distance;
        }
        *n_out = got;
    } catch (const cv::Exception &e) {
        return from_exception(err, "gait_cv_matcher_knn", e);
    } catch (const std::bad_alloc &) {
        return gait_error_set(err, GAIT_ENOMEM, "gait_cv_matcher_knn: out of memory");
    }
    return GAIT_OK;
}

extern "C" void gait_cv_matcher_cleanup(gait_cv_matcher *m)
{
    delete m;
}

extern "C" int gait_cv_set_threads(int n)
{
    int prev = cv::getNumThreads();
    try {
        cv::setNumThreads(n);
    } catch (...) {
    }
    return prev;
}
