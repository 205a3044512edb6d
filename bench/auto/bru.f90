!----------------------------------------------------------------------
!   bru : Brusselator chain, N = NDIM/2 cells, Dirichlet ends.
!     u_i' = A - (B+1) u_i + u_i^2 v_i + du (u_{i-1} - 2u_i + u_{i+1})
!     v_i' = B u_i - u_i^2 v_i       + dv (v_{i-1} - 2v_i + v_{i+1})
!     u_0 = u_{N+1} = A,  v_0 = v_{N+1} = B/A
!     du = PAR(3)*(N+1)^2, dv = PAR(4)*(N+1)^2
!   PAR(1)=B (continuation parameter), PAR(2)=A, PAR(3)=0.006, PAR(4)=0.002
!   State ordering is interleaved: U(2i-1)=u_i, U(2i)=v_i.
!   N is taken from NDIM (set in the constants file), so a single
!   executable serves every N.  The analytic Jacobian (DFDU, DFDP) is
!   supplied and used when the constants file says JAC=1.
!----------------------------------------------------------------------
      SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
      IMPLICIT NONE
      INTEGER NDIM, IJAC, ICP(*)
      DOUBLE PRECISION U(NDIM), PAR(*), F(NDIM)
      DOUBLE PRECISION DFDU(NDIM,NDIM), DFDP(NDIM,*)
      INTEGER N, I, IU, IV
      DOUBLE PRECISION A, B, DU, DV, H2, UL, UR, VL, VR, UI, VI

      N  = NDIM/2
      B  = PAR(1)
      A  = PAR(2)
      H2 = DBLE(N+1)**2
      DU = PAR(3)*H2
      DV = PAR(4)*H2

      DO I=1,N
         IU = 2*I-1
         IV = 2*I
         UI = U(IU)
         VI = U(IV)
         IF (I.EQ.1) THEN
            UL = A
            VL = B/A
         ELSE
            UL = U(IU-2)
            VL = U(IV-2)
         ENDIF
         IF (I.EQ.N) THEN
            UR = A
            VR = B/A
         ELSE
            UR = U(IU+2)
            VR = U(IV+2)
         ENDIF
         F(IU) = A - (B+1.d0)*UI + UI*UI*VI + DU*(UL - 2.d0*UI + UR)
         F(IV) = B*UI - UI*UI*VI + DV*(VL - 2.d0*VI + VR)
      ENDDO

      IF (IJAC.EQ.0) RETURN

      DFDU(1:NDIM,1:NDIM) = 0.d0
      DO I=1,N
         IU = 2*I-1
         IV = 2*I
         UI = U(IU)
         VI = U(IV)
         DFDU(IU,IU) = -(B+1.d0) + 2.d0*UI*VI - 2.d0*DU
         DFDU(IU,IV) = UI*UI
         DFDU(IV,IU) = B - 2.d0*UI*VI
         DFDU(IV,IV) = -UI*UI - 2.d0*DV
         IF (I.GT.1) THEN
            DFDU(IU,IU-2) = DU
            DFDU(IV,IV-2) = DV
         ENDIF
         IF (I.LT.N) THEN
            DFDU(IU,IU+2) = DU
            DFDU(IV,IV+2) = DV
         ENDIF
      ENDDO

      IF (IJAC.EQ.1) RETURN

!     Derivative w.r.t. PAR(1)=B (the only continuation parameter used).
!     B enters through -(B+1)u_i, B u_i and the boundary values v_0, v_{N+1}.
      DO I=1,N
         IU = 2*I-1
         IV = 2*I
         DFDP(IU,1) = -U(IU)
         DFDP(IV,1) =  U(IU)
      ENDDO
      DFDP(2,1)    = DFDP(2,1)    + DV/A
      DFDP(NDIM,1) = DFDP(NDIM,1) + DV/A
      END SUBROUTINE FUNC

      SUBROUTINE STPNT(NDIM,U,PAR,T)
      IMPLICIT NONE
      INTEGER NDIM, I
      DOUBLE PRECISION U(NDIM), PAR(*), T
!     B, A, du/(N+1)^2, dv/(N+1)^2 ; homogeneous equilibrium u=A, v=B/A
      PAR(1)=4.5d0
      PAR(2)=2.d0
      PAR(3)=0.006d0
      PAR(4)=0.002d0
      DO I=1,NDIM/2
         U(2*I-1)=PAR(2)
         U(2*I)  =PAR(1)/PAR(2)
      ENDDO
      END SUBROUTINE STPNT

      SUBROUTINE BCND
      END SUBROUTINE BCND
      SUBROUTINE ICND
      END SUBROUTINE ICND
      SUBROUTINE FOPT
      END SUBROUTINE FOPT
      SUBROUTINE PVLS
      END SUBROUTINE PVLS
