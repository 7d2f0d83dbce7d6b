(define (domain lights)
  (:requirements :typing :probabilistic-effects)
  (:types light)
  (:predicates (on ?l - light) (broken ?l - light))
  (:action switch
    :parameters (?l - light)
    :precondition (and (not (on ?l)) (not (broken ?l)))
    :effect (probabilistic 0.7 (on ?l)
                           0.4 (broken ?l))))
