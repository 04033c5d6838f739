/* gaitid core: biometric and diagnostic performance figures in the manner
 * of ISO/IEC 19795-1: CMC and rank-1, FMR/FNMR, DET, EER, open-set
 * detection-and-identification rate at a false-positive identification
 * rate, ROC AUC.
 *
 * Comparison scores here are dissimilarities (distances): a comparison is a
 * "match" when its distance is <= the threshold. Buffers are the caller's;
 * functions that sort need a copy and say so (scratch).
 */
#ifndef GAIT_EVAL_H
#define GAIT_EVAL_H

#include <stddef.h>

#include "gait/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* FMR(t) = #{impostor <= t} / n_imp, FNMR(t) = #{genuine > t} / n_gen. */
double gait_eval_fmr(const double *impostor, size_t n_imp, double t);
double gait_eval_fnmr(const double *genuine, size_t n_gen, double t);

/* Equal error rate: the threshold sweep over all observed distances, EER
 * at the crossing (mean of FMR and FNMR where |FMR - FNMR| is smallest,
 * interpolated between neighbouring thresholds). *thr when not NULL. */
int gait_eval_eer(const double *genuine, size_t n_gen, const double *impostor, size_t n_imp,
                  double *eer, double *thr, gait_error *err);

/* FNMR at the largest threshold whose FMR <= target (e.g. 0.01). */
int gait_eval_fnmr_at_fmr(const double *genuine, size_t n_gen, const double *impostor,
                          size_t n_imp, double target_fmr, double *fnmr, double *thr,
                          gait_error *err);

/* DET curve at n_pts thresholds spread over the observed distances:
 * fmr[i], fnmr[i] (ascending threshold). */
int gait_eval_det(const double *genuine, size_t n_gen, const double *impostor, size_t n_imp,
                  size_t n_pts, double *fmr, double *fnmr, gait_error *err);

/* CMC from the rank (1-based; 0 = true subject absent) of the true subject
 * of each probe: cmc[r-1] = fraction of probes with rank <= r, r = 1..max_rank. */
int gait_eval_cmc(const size_t *rank, size_t n_probes, size_t max_rank, double *cmc,
                  gait_error *err);

/* Open-set identification (ISO/IEC 19795-1, 7.5): known probes with their
 * rank-1 correctness and best distance; unknown probes (subject not in the
 * gallery) with their best distance. Threshold t = the largest with
 * FPIR(t) = #{unknown best <= t} / n_unk <= target_fpir; DIR(t) = #{known
 * rank-1 correct and best <= t} / n_known. */
int gait_eval_dir_at_fpir(const int *known_correct, const double *known_best, size_t n_known,
                          const double *unknown_best, size_t n_unk, double target_fpir,
                          double *dir, double *thr, gait_error *err);

/* ROC AUC that `pos` scores higher than `neg` (Mann-Whitney U / (n_p n_n),
 * ties count 1/2). */
int gait_eval_auc(const double *pos, size_t n_pos, const double *neg, size_t n_neg, double *auc,
                  gait_error *err);

#ifdef __cplusplus
}
#endif

#endif
